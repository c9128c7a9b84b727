// The viewer's request handling (tools/serve/routes.hpp) on arbitrary bytes:
// Boost.Beast's parser reads them as one HTTP request (with the server's
// limits), then the viewer's rules route it; the same bytes as a WebSocket
// message of /api/stream. route() never throws (every fault is a status);
// parse_stream_message refuses only with a Refusal. Anything else escaping
// is a finding.
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http.hpp>
#include <cstdlib>

#include "fuzz_support.hpp"
#include "routes.hpp"

namespace {

const clrender::serve::Policy& policy() {
  static const clrender::serve::Policy p = [] {
    clrender::serve::Policy q;
    q.token = "0123456789abcdef0123456789abcdef";
    q.allowed_hosts = {"127.0.0.1:8080", "localhost:8080"};
    q.start_volume = "builtin:marschner-lobb:32";
    return q;
  }();
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace http = boost::beast::http;
  const std::string text(reinterpret_cast<const char*>(data), size);
  http::request_parser<http::string_body> parser;
  parser.body_limit(clrender::serve::kMaxBodyBytes);
  parser.header_limit(64 * 1024);
  boost::beast::error_code ec;
  parser.eager(true);
  parser.put(boost::asio::buffer(text), ec);
  if (!ec && parser.is_header_done() && !parser.is_done()) parser.put_eof(ec);
  if (!ec && parser.is_done()) {
    const clrender::serve::Routed r = clrender::serve::route(parser.get(), policy());
    if (r.status < 200 || r.status > 599) std::abort();
    if (r.action == clrender::serve::Action::PutScene && !r.scene) std::abort();
  }
  std::uint64_t id = 0;
  try {
    (void)clrender::serve::parse_stream_message(text, policy(), id);
  } catch (const clrender::serve::Refusal& refusal) {
    if (refusal.status != 400 && refusal.status != 403) std::abort();
  }
  return 0;
}
