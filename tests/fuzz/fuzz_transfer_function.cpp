// Transfer-function JSON (host/io/transfer_function_json.cpp), parsed from
// memory: the file wrapper around it adds only the open and read checks.
#include <clrender/io.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  clrender::fuzz::expect_clean([&] { (void)clrender::parse_transfer_function(text, "fuzz"); });
  return 0;
}
