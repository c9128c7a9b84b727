// The smallest program built on clrender: make (or load) a volume, give it a
// transfer function with two isosurfaces, render it on an OpenCL device and
// write the image.
//
//   minimal OUT.png [VOLUME_FILE]
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <clrender/renderer.hpp>
#include <cmath>
#include <iostream>
#include <vector>

using namespace clrender;

// Your own data: here the distance from the centre of a 64^3 grid, x fastest.
Volume make_volume() {
  const int n = 64;
  std::vector<float> values;
  values.reserve(std::size_t(n) * n * n);
  for (int k = 0; k < n; ++k) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const double x = i - 31.5, y = j - 31.5, z = k - 31.5;
        values.push_back(float(std::sqrt(x * x + y * y + z * z)));
      }
    }
  }
  return Volume::from_floats({n, n, n}, /*spacing=*/{1.0, 1.0, 1.0}, /*origin=*/{0.0, 0.0, 0.0},
                             values);
}

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: minimal OUT.png [VOLUME_FILE]\n";
    return 2;
  }
  try {
    // Readers' warnings (e.g. a rotated grid) go to a Log; this one prints them.
    Log warnings([](const LogMessage& m) { std::cerr << to_string(m) << '\n'; });
    const Volume volume = argc > 2 ? read_volume(argv[2], {&warnings}) : make_volume();

    // A faint blue haze plus two isosurfaces (value in data units, opacity,
    // colour): every crossing of one has exactly its opacity.
    const std::vector<Isosurface> isos = {{12.0, 0.5, {1.0, 0.4, 0.1}},
                                          {24.0, 0.3, {0.2, 0.4, 1.0}}};
    TransferFunction tf({{0.0, {0.3, 0.5, 1.0}}}, {{0.0, 0.4}, {0.6, 0.0}}, isos,
                        std::pair<double, double>{0.0, 32.0});

    Device device;  // CLRENDER_DEVICE / CLRENDER_DEVICE_TYPE choose one; GPUs first
    Renderer renderer(device);
    renderer.set_volume(volume);
    renderer.set_transfer_function(tf);

    Camera camera;  // an orbit around the volume's bounding sphere
    camera.azimuth_deg = 30.0;
    camera.elevation_deg = 20.0;
    camera.zoom = 1.6;        // the view divided by 1.6: closer
    RenderSettings settings;  // scale-invariant integral, pre-integrated
    settings.width = 256;
    settings.height = 256;
    settings.shading = Shading::Phong;  // one headlight by default

    const Image image = renderer.render(camera, settings);
    write_image(argv[1], image, glm::dvec4(0.0, 0.0, 0.0, 1.0));  // over black
    std::cout << "wrote " << argv[1] << " (" << image.width << "x" << image.height << ", "
              << renderer.last_stats().kernel_ms << " ms on " << device.description() << ")\n";
    return 0;
  } catch (const Error& e) {
    std::cerr << "minimal: " << e.what() << "\n";
    return 1;
  }
}
