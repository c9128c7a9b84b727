// DeviceType's names, as the CLI's --device-type and CLRENDER_DEVICE_TYPE
// give them; no device is needed.
#include <gtest/gtest.h>

#include <clrender/device.hpp>
#include <clrender/error.hpp>
#include <cstdlib>
#include <string>

using namespace clrender;

TEST(DeviceType, NamesRoundTripInAnyCase) {
  for (DeviceType t :
       {DeviceType::CPU, DeviceType::GPU, DeviceType::Accelerator, DeviceType::Other}) {
    EXPECT_EQ(parse_device_type(to_string(t), "--device-type"), t);
  }
  EXPECT_STREQ(to_string(DeviceType::GPU), "gpu");
  EXPECT_EQ(parse_device_type("GPU", "--device-type"), DeviceType::GPU);
  EXPECT_EQ(parse_device_type("Accelerator", "x"), DeviceType::Accelerator);
}

TEST(DeviceType, ABadNameIsAOneLineInputErrorNamingItsSource) {
  try {
    parse_device_type("fpga", "--device-type");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--device-type: device type 'fpga' is not one of cpu, gpu, accelerator, other");
  }
  EXPECT_THROW(parse_device_type("", "x"), InputError);
}

TEST(DeviceType, ABadEnvironmentValueFailsBeforeAnyDeviceIsTouched) {
  const char* old = std::getenv("CLRENDER_DEVICE_TYPE");
  const std::string saved = old ? old : "";
  setenv("CLRENDER_DEVICE_TYPE", "quantum", 1);
  try {
    Device d;
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("CLRENDER_DEVICE_TYPE: device type 'quantum'"),
              std::string::npos)
        << e.what();
  }
  if (old) {
    setenv("CLRENDER_DEVICE_TYPE", saved.c_str(), 1);
  } else {
    unsetenv("CLRENDER_DEVICE_TYPE");
  }
}
