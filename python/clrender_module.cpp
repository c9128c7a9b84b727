// clrender._clrender: the C++ half of the Python module. It exposes the
// library's Scene (and its key table), volumes made from numpy arrays
// without a copy, the devices, and a renderer that keeps the uploaded
// volume and tables between frames. The Python half
// (python/clrender/__init__.py) turns keyword arguments into scene keys.
//
// Rendering releases the GIL. Arrays handed to Python (images, a volume's
// voxels) share the C++ object's memory through a capsule; arrays taken
// from Python are kept alive by a reference released under the GIL.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <climits>
#include <cstdio>
#include <clrender/device.hpp>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <clrender/renderer.hpp>
#include <clrender/scene.hpp>
#include <clrender/session.hpp>
#ifdef CLRENDER_MPI
#include <clrender/mpi.hpp>
#endif
#include <clrender/slice.hpp>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace py = pybind11;
using namespace clrender;

namespace {

// The module's exception types (created in PYBIND11_MODULE, owned by the
// module object; these handles borrow them).
py::handle error_type, input_error_type, device_error_type, build_error_type;

py::handle make_exception(py::module_& m, const char* name, py::tuple bases, const char* doc) {
  const std::string qualified = std::string("clrender.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases.ptr(), nullptr);
  if (!type) throw py::error_already_set();
  m.attr(name) = py::reinterpret_steal<py::object>(type);
  return type;
}

// --- Volumes from numpy -------------------------------------------------------

std::optional<VoxelType> kept_type(const py::dtype& dtype) {
  // Only native byte order is kept as is ('=' native, '|' not applicable).
  const char order = dtype.attr("byteorder").cast<std::string>()[0];
  if (order != '=' && order != '|') return std::nullopt;
  const char kind = dtype.kind();
  const auto size = dtype.itemsize();
  if (kind == 'u' && size == 1) return VoxelType::UInt8;
  if (kind == 'i' && size == 2) return VoxelType::Int16;
  if (kind == 'u' && size == 2) return VoxelType::UInt16;
  if (kind == 'f' && size == 4) return VoxelType::Float32;
  return std::nullopt;
}

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    s += (i ? ", " : "") + std::to_string(a.shape(i));
  }
  return s + (a.ndim() == 1 ? ",)" : ")");
}

/// A Volume over a numpy array indexed [z, y, x]. uint8, int16, uint16 and
/// float32 arrays in C order and native byte order are used in place; other
/// layouts are copied to C order, bool to uint8 and other real types to
/// float32 (as the NRRD reader converts them). The voxel types' names
/// (to_string) are numpy's.
Volume volume_from_array(const py::array& array, glm::dvec3 spacing, glm::dvec3 origin) {
  const py::dtype dtype = array.dtype();
  const char kind = dtype.kind();
  const std::string dtype_name = py::str(py::handle(dtype)).cast<std::string>();
  if (kind == 'c') {
    throw py::type_error("volume: complex arrays (" + dtype_name +
                         ") are not supported; give the real part or the magnitude");
  }
  if (kind == 'O') throw py::type_error("volume: object arrays are not supported");
  if (kind != 'b' && kind != 'i' && kind != 'u' && kind != 'f') {
    throw py::type_error("volume: arrays of " + dtype_name + " are not supported (real numbers)");
  }
  if (array.ndim() != 3) {
    throw InputError("volume: the array has shape " + shape_text(array) +
                     "; it needs 3 axes, indexed [z, y, x]");
  }
  if (array.size() == 0) throw InputError("volume: the array is empty, shape " + shape_text(array));
  for (py::ssize_t a = 0; a < 3; ++a) {
    if (array.shape(a) > INT_MAX)
      throw InputError("volume: shape " + shape_text(array) + " is too large");
  }
  const std::optional<VoxelType> kept = kept_type(dtype);
  const VoxelType type = kept ? *kept : kind == 'b' ? VoxelType::UInt8 : VoxelType::Float32;
  // The same object when the array is already C-contiguous of that type.
  const py::array c_order =
      py::module_::import("numpy").attr("ascontiguousarray")(array, py::dtype(to_string(type)));
  const glm::ivec3 dims(int(c_order.shape(2)), int(c_order.shape(1)), int(c_order.shape(0)));
  const std::size_t size = std::size_t(c_order.nbytes());
  const auto* bytes = static_cast<const std::byte*>(c_order.data());
  auto* reference = new py::object(c_order);
  // The Volume (and its copies, a Renderer's among them) keep the array;
  // the last one may go on a thread without the GIL.
  std::shared_ptr<const std::byte> data(bytes, [reference](const std::byte*) {
    if (!Py_IsInitialized()) return;  // at exit: left to the interpreter
    py::gil_scoped_acquire gil;
    delete reference;
  });
  py::gil_scoped_release unlocked;  // the check reads every voxel
  return Volume(dims, spacing, origin, type, std::move(data), size);
}

/// The voxels of `volume` as a read-only array [z, y, x] sharing its memory;
/// `owner` (the Python Volume) keeps it alive.
py::array voxel_array(const Volume& volume, py::handle owner) {
  const glm::ivec3 d = volume.dims();
  const py::dtype dtype(to_string(volume.type()));
  const auto item = py::ssize_t(voxel_size(volume.type()));
  py::array a(dtype, {py::ssize_t(d.z), py::ssize_t(d.y), py::ssize_t(d.x)},
              {item * d.x * d.y, item * d.x, item}, volume.bytes().data(), owner);
  // Copies of the Volume share these bytes and never expect them to change.
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

py::tuple vec3_tuple(glm::dvec3 v) { return py::make_tuple(v.x, v.y, v.z); }

glm::dvec3 vec3_of(const std::vector<double>& v, const char* what) {
  if (v.size() != 3) throw InputError(std::string(what) + ": needs 3 numbers (x, y, z)");
  return {v[0], v[1], v[2]};
}

// --- Images to numpy ----------------------------------------------------------

/// The per-pixel channels of an Image besides rgba, by their Python names.
std::vector<std::pair<const char*, std::vector<float> Image::*>> plane_channels() {
  return {{"value", &Image::value}, {"depth", &Image::depth}};
}

/// rgba (height, width, 4), and a dict of the other channels present
/// (height, width), all sharing the image's memory.
std::pair<py::array, py::dict> image_arrays(Image&& image) {
  auto* held = new Image(std::move(image));
  const py::capsule owner(held, [](void* p) { delete static_cast<Image*>(p); });
  const py::ssize_t h = held->height, w = held->width;
  py::array rgba(py::dtype::of<float>(), {h, w, py::ssize_t(4)}, held->rgba.data(), owner);
  py::dict planes;
  for (const auto& [name, member] : plane_channels()) {
    std::vector<float>& channel = held->*member;
    if (!channel.empty())
      planes[name] = py::array(py::dtype::of<float>(), {h, w}, channel.data(), owner);
  }
  return {rgba, planes};
}

/// An Image from a float array (height, width, 4) and the other channels
/// (a dict of (height, width) arrays; None values are left out).
Image image_of(const py::array& rgba_in, const py::dict& planes) {
  using Floats = py::array_t<float, py::array::c_style | py::array::forcecast>;
  const auto rgba = Floats::ensure(rgba_in);
  if (!rgba || rgba.ndim() != 3 || rgba.shape(2) != 4 || rgba.shape(0) < 1 || rgba.shape(1) < 1) {
    throw InputError("image: needs a float array of shape (height, width, 4), got " +
                     shape_text(rgba_in));
  }
  Image image(int(rgba.shape(1)), int(rgba.shape(0)));
  std::copy(rgba.data(), rgba.data() + rgba.size(), image.rgba.begin());
  for (const auto& [name, member] : plane_channels()) {
    if (!planes.contains(name) || planes[name].is_none()) continue;
    const auto plane = Floats::ensure(planes[name]);
    if (!plane || plane.ndim() != 2 || plane.shape(0) != rgba.shape(0) ||
        plane.shape(1) != rgba.shape(1)) {
      throw InputError(std::string("image: the ") + name + " channel needs shape (height, width)");
    }
    (image.*member).assign(plane.data(), plane.data() + plane.size());
  }
  return image;
}

// --- Devices --------------------------------------------------------------------

DeviceSelector selector_of(const std::string& name, const std::string& type) {
  return {name, type.empty() ? std::nullopt
                             : std::optional<DeviceType>(parse_device_type(type, "device-type"))};
}

// One Device per selector for the whole process, so that successive
// renders reuse its context and compiled programs (the CLI makes one per
// run). Cleared at interpreter exit (atexit), before the OpenCL runtime
// goes away; a renderer still alive keeps its own reference.
std::mutex devices_mutex;
std::map<std::string, std::shared_ptr<Device>>* devices =
    new std::map<std::string, std::shared_ptr<Device>>;

std::shared_ptr<Device> shared_device(const std::string& name, const std::string& type) {
  const DeviceSelector selector = selector_of(name, type);
  // The environment is part of the choice when the selector is empty.
  auto env = [](const char* n) -> std::string {
    const char* v = std::getenv(n);
    return v ? v : "";
  };
  const std::string key =
      name + '\n' + type + '\n' + env("CLRENDER_DEVICE") + '\n' + env("CLRENDER_DEVICE_TYPE");
  {
    std::lock_guard<std::mutex> lock(devices_mutex);
    if (auto it = devices->find(key); it != devices->end()) return it->second;
  }
  auto device = std::make_shared<Device>(selector);  // outside the lock: slow
  std::lock_guard<std::mutex> lock(devices_mutex);
  return devices->emplace(key, device).first->second;
}

py::dict device_dict(const DeviceInfo& d) {
  py::dict out;
  out["platform_index"] = d.platform_index;
  out["device_index"] = d.device_index;
  out["platform"] = d.platform_name;
  out["name"] = d.device_name;
  out["type"] = to_string(d.type);
  out["version"] = d.version;
  out["global_mem_bytes"] = d.global_mem_bytes;
  out["max_alloc_bytes"] = d.max_alloc_bytes;
  out["compute_units"] = d.compute_units;
  return out;
}

// --- The renderer --------------------------------------------------------------

// One rendered image with its stats, its scene as JSON and its wall time.
struct RenderedFrame {
  Image image;
  RenderStats stats;
  std::string scene_json;
  double wall_ms = 0.0;
};

/// The session's devices: one named device (or the default) is the
/// module's shared one (shared_device: its programs are built once for every
/// renderer); a list or device fission opens this renderer's own.
std::vector<std::shared_ptr<Device>> python_devices(const Scene& scene) {
  const SceneOutput& out = scene.output;
  if (out.device.find(',') != std::string::npos || out.sub_devices > 1) {
    return open_scene_devices(scene);
  }
  return {shared_device(out.device, out.device_type)};
}

/// The ranks, when the interpreter was started by mpirun with several: a
/// script run on every rank renders over them all (each rank makes the
/// same calls; rank 0 gets the images). Made at import, ended at exit.
std::shared_ptr<Cluster>* ranks = new std::shared_ptr<Cluster>();

SceneSessionOptions session_options() {
  SceneSessionOptions o;
  o.cluster = *ranks;
  return o;
}

/// A scene's renders: a SceneSession (which loads, opens and uploads only
/// what changed) behind a lock, with the turntable and timed frames of the
/// CLI. Locked: a renderer shared by Python threads renders one frame at a
/// time. The lock is never taken with the GIL held (the bindings release
/// it first): a render may need the GIL to let go of an array.
class SceneRenderer {
 public:
  /// A volume given from Python (an array, read_volume) instead of the
  /// scene's source; nullopt: the scene's again.
  void set_volume(std::optional<Volume> volume) {
    std::lock_guard<std::mutex> lock(mutex_);
    session_.set_volume(std::move(volume));
  }

  /// The next render reloads the transfer function (a file changed on disk).
  void reload_transfer_function() {
    std::lock_guard<std::mutex> lock(mutex_);
    session_.reload_transfer_function();
  }

  /// One image, or the scene's turntable frames. Called without the GIL.
  std::vector<RenderedFrame> render(const Scene& scene) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<RenderedFrame> frames;
    if (scene.output.slice) {
      std::optional<Image> image = session_.render(scene);
      if (image) frames.push_back({std::move(*image), {}, session_.metadata_json(scene)});
      return frames;
    }
    const int n = scene.output.turntable;
    if (n > 0) {
      auto last = std::chrono::steady_clock::now();
      session_.render_turntable(scene, [&](int, const Scene& frame, const Image& image) {
        const auto now = std::chrono::steady_clock::now();
        frames.push_back({image, session_.last_stats(), session_.metadata_json(frame),
                          std::chrono::duration<double, std::milli>(now - last).count()});
        last = now;
      });
      return frames;
    }
    frames.push_back(render_one(scene));
    // --frames N: N more renders, timed (as the CLI's timing run).
    for (const FrameTiming& t : session_.time_frames(scene, scene.output.frames)) {
      timed_kernel_ms_.push_back(t.kernel_ms);
      timed_wall_ms_.push_back(t.wall_ms);
    }
    return frames;
  }

  std::map<std::string, long> counters() const {
    std::lock_guard<std::mutex> lock(mutex_);
    const SessionCounters& c = session_.counters();
    return {{"volume_uploads", c.volume_uploads},
            {"volume_loads", c.volume_loads},
            {"transfer_function_loads", c.transfer_function_loads},
            {"transfer_function_sets", c.transfer_function_sets},
            {"device_opens", c.device_opens},
            {"table_builds", c.table_builds},
            {"renders", c.renders}};
  }

  std::string device() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return session_.device_description();
  }

  std::pair<std::vector<double>, std::vector<double>> take_timings() {
    std::lock_guard<std::mutex> lock(mutex_);
    auto out = std::make_pair(std::move(timed_kernel_ms_), std::move(timed_wall_ms_));
    timed_kernel_ms_.clear();
    timed_wall_ms_.clear();
    return out;
  }

  std::optional<Volume> volume() const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (session_.volume_version() == 0) return std::nullopt;
    return session_.volume();
  }

 private:
  /// One frame; over ranks, with no image but on rank 0.
  RenderedFrame render_one(const Scene& frame) {
    const auto t0 = std::chrono::steady_clock::now();
    std::optional<Image> image = session_.render(frame);
    const auto t1 = std::chrono::steady_clock::now();
    return {image ? std::move(*image) : Image(), session_.last_stats(),
            session_.metadata_json(frame), std::chrono::duration<double, std::milli>(t1 - t0).count()};
  }

  mutable std::mutex mutex_;
  SceneSession session_{python_devices, session_options()};
  std::vector<double> timed_kernel_ms_, timed_wall_ms_;
};

py::dict stats_dict(const RenderedFrame& f) {
  py::dict d;
  d["kernel_ms"] = f.stats.kernel_ms;
  d["samples"] = f.stats.samples;
  d["table_ms"] = f.stats.table_ms;
  d["table_rebuilt"] = f.stats.table_rebuilt;
  d["voxel_layout"] = to_string(f.stats.voxel_layout);
  d["wall_ms"] = f.wall_ms;
  return d;
}

}  // namespace

PYBIND11_MODULE(_clrender, m) {
  m.doc() = "clrender's C++ core; use the clrender package, not this module";
  m.attr("__version__") = CLRENDER_VERSION;

  const py::module_ builtins = py::module_::import("builtins");
  error_type = make_exception(m, "Error", py::make_tuple(builtins.attr("Exception")),
                              "Base of every error clrender raises.");
  input_error_type =
      make_exception(m, "InputError", py::make_tuple(error_type, builtins.attr("ValueError")),
                     "Bad input: a file, key or value that cannot be used (one line naming it).");
  device_error_type =
      make_exception(m, "DeviceError", py::make_tuple(error_type, builtins.attr("RuntimeError")),
                     "An OpenCL call failed (the call, the CL_* code and a hint).");
  build_error_type = make_exception(m, "BuildError", py::make_tuple(device_error_type),
                                    "A kernel program failed to build (with the build log).");
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const BuildError& e) {
      PyErr_SetString(build_error_type.ptr(), e.what());
    } catch (const DeviceError& e) {
      PyErr_SetString(device_error_type.ptr(), e.what());
    } catch (const InputError& e) {
      PyErr_SetString(input_error_type.ptr(), e.what());
    } catch (const Error& e) {
      PyErr_SetString(error_type.ptr(), e.what());
    }
  });
#ifdef CLRENDER_MPI
  if (launched_by_mpirun()) {
    *ranks = std::make_shared<MpiCluster>(nullptr, nullptr, [](const std::string& line) {
      std::fprintf(stderr, "clrender: %s\n", line.c_str());
      std::fflush(stderr);
    });
  }
#endif
  py::module_::import("atexit").attr("register")(py::cpp_function([] {
    std::map<std::string, std::shared_ptr<Device>> gone;
    {
      std::lock_guard<std::mutex> lock(devices_mutex);
      gone.swap(*devices);
    }
    py::gil_scoped_release unlocked;  // a Device's destructor waits for its queue
    gone.clear();
    ranks->reset();  // MPI_Finalize, once every session using it is gone
  }));
  m.def(
      "ranks",
      [] {
        const std::shared_ptr<Cluster>& c = *ranks;
        return c ? py::make_tuple(c->rank(), c->size()) : py::make_tuple(0, 1);
      },
      "(this rank, ranks): under mpirun with several, every render is over them all.");

  // --- The scene format ---
  m.def(
      "scene_keys",
      [] {
        py::list keys;
        const Scene defaults;
        for (const SceneKey& k : scene_keys()) {
          keys.append(py::make_tuple(k.name, to_string(k.kind), k.help, k.value_type,
                                     scene_value_text(defaults, k.name)));
        }
        return keys;
      },
      "The scene format's keys: (name, kind, help, value type, default text).");

  py::class_<Scene>(m, "Scene", "clrender::Scene: a whole render as one value.")
      .def(py::init<>())
      .def_static("parse", &parse_scene, py::arg("json"), py::arg("source_name"),
                  py::arg("base_dir"))
      .def_static("read", &read_scene, py::arg("path"))
      .def("copy", [](const Scene& s) { return Scene(s); })
      .def("apply", &apply_scene_values, py::arg("values"), py::arg("base_dir") = "",
           py::arg("key_prefix") = "")
      .def("validate", &Scene::validate)
      .def("value_text", &scene_value_text, py::arg("key"))
      .def(
          "to_json",
          [](const Scene& s, bool defaults, bool pretty, bool output_path) {
            SceneWriteOptions o;
            o.defaults = defaults;
            o.pretty = pretty;
            o.output_path = output_path;
            return scene_to_json(s, o);
          },
          py::arg("defaults") = true, py::arg("pretty") = false, py::arg("output_path") = true)
      .def_property_readonly("output_path", [](const Scene& s) { return s.output.path; })
      .def_property_readonly("background", [](const Scene& s) -> py::object {
        if (!s.background) return py::none();
        const glm::dvec4 c = *s.background;
        return py::make_tuple(c.r, c.g, c.b, c.a);
      });

  // --- Volumes ---
  py::class_<Volume>(
      m, "Volume", R"(A volume: voxels indexed [z, y, x] (x fastest), spacing and origin in x, y, z.

Volume(array, spacing=(1, 1, 1), origin=(0, 0, 0)): uint8, int16, uint16 and
float32 arrays in C order are used in place (no copy; the array must not
change while the volume is in use); other layouts and types are copied
(bool to uint8, other real types to float32).)")
      .def(py::init([](const py::object& values, const std::vector<double>& spacing,
                       const std::vector<double>& origin) {
             // Anything numpy takes for an array (nested lists, array-likes).
             const py::array array = py::module_::import("numpy").attr("asarray")(values);
             return volume_from_array(array, vec3_of(spacing, "spacing"),
                                      vec3_of(origin, "origin"));
           }),
           py::arg("array"), py::arg("spacing") = std::vector<double>{1, 1, 1},
           py::arg("origin") = std::vector<double>{0, 0, 0})
      .def_static(
          "_load",
          [](const Scene& scene) {
            py::gil_scoped_release unlocked;
            return load_volume(scene);
          },
          "The volume of a scene (its volume, raw-* and spacing-scale keys).")
      .def_property_readonly(
          "array", [](py::object self) { return voxel_array(self.cast<const Volume&>(), self); },
          "The voxels, [z, y, x], read-only, sharing the volume's memory.")
      .def_property_readonly("shape",
                             [](const Volume& v) {
                               const glm::ivec3 d = v.dims();
                               return py::make_tuple(d.z, d.y, d.x);
                             })
      .def_property_readonly("dims",
                             [](const Volume& v) {
                               const glm::ivec3 d = v.dims();
                               return py::make_tuple(d.x, d.y, d.z);
                             })
      .def_property_readonly("spacing", [](const Volume& v) { return vec3_tuple(v.spacing()); })
      .def_property_readonly("origin", [](const Volume& v) { return vec3_tuple(v.origin()); })
      .def_property_readonly("dtype", [](const Volume& v) { return to_string(v.type()); })
      .def_property_readonly(
          "value_range",
          [](const Volume& v) { return py::make_tuple(v.value_min(), v.value_max()); })
      .def_property_readonly("field",
                             [](const Volume& v) -> py::object {
                               if (!v.field()) return py::none();
                               return py::str(v.field()->name());
                             })
      .def("scaled", &Volume::scaled, py::arg("k"),
           "The same voxels (shared) with spacing and origin times k.")
      .def("__repr__", [](const Volume& v) {
        const glm::ivec3 d = v.dims();
        const glm::dvec3 s = v.spacing();
        return "clrender.Volume(shape=(" + std::to_string(d.z) + ", " + std::to_string(d.y) + ", " +
               std::to_string(d.x) + "), dtype=" + to_string(v.type()) + ", spacing=(" +
               py::str(py::float_(s.x)).cast<std::string>() + ", " +
               py::str(py::float_(s.y)).cast<std::string>() + ", " +
               py::str(py::float_(s.z)).cast<std::string>() + "))";
      });

  // --- Rendering ---
  const auto release = py::call_guard<py::gil_scoped_release>();
  py::class_<SceneRenderer>(m, "SceneRenderer")
      .def(py::init<>())
      .def("set_volume", &SceneRenderer::set_volume, py::arg("volume"), release)
      .def("reload_transfer_function", &SceneRenderer::reload_transfer_function, release)
      .def("counters", &SceneRenderer::counters, release)
      .def("device", &SceneRenderer::device, release)
      .def("volume", &SceneRenderer::volume, release)
      .def("take_timings", &SceneRenderer::take_timings, release)
      .def(
          "render",
          [](SceneRenderer& r, const Scene& scene) {
            std::vector<RenderedFrame> frames;
            {
              py::gil_scoped_release unlocked;
              frames = r.render(scene);
            }
            // Over ranks, only rank 0 has images.
            if (frames.empty() || frames[0].image.width == 0) return py::object(py::none());
            py::list out;
            for (RenderedFrame& f : frames) {
              py::dict stats = stats_dict(f);
              std::string json = std::move(f.scene_json);
              auto [rgba, planes] = image_arrays(std::move(f.image));
              out.append(py::make_tuple(rgba, planes, stats, json));
            }
            return py::object(out);
          },
          py::arg("scene"),
          "[(rgba, {value, depth}, stats, scene JSON)], one per frame; None on ranks other "
          "than 0 under mpirun; without the GIL.");

  m.def(
      "list_devices",
      [] {
        py::list out;
        for (const DeviceInfo& d : list_devices()) out.append(device_dict(d));
        return out;
      },
      "Every OpenCL device of every platform.");
  m.def(
      "device_description",
      [](const std::string& name, const std::string& type) {
        return shared_device(name, type)->description();
      },
      py::arg("name") = "", py::arg("type") = "", release);

  // --- Files ---
  m.def(
      "write_image",
      [](const std::string& path, const py::array& rgba, const py::dict& planes,
         const py::object& background, const std::string& scene_json) {
        Image image = image_of(rgba, planes);
        std::optional<glm::dvec4> bg;
        if (!background.is_none()) {
          const auto c = background.cast<std::vector<double>>();
          if (c.size() != 3 && c.size() != 4) {
            throw InputError("background: needs 3 or 4 values R,G,B[,A] in [0, 1]");
          }
          bg = glm::dvec4(c[0], c[1], c[2], c.size() == 4 ? c[3] : 1.0);
        }
        py::gil_scoped_release unlocked;
        write_image(path, image, bg, ImageMetadata{scene_json, scene_json});
      },
      py::arg("path"), py::arg("rgba"), py::arg("planes") = py::dict(),
      py::arg("background") = py::none(), py::arg("scene_json") = "");
  m.def(
      "check_transfer_function",
      [](const std::string& json, const std::string& source) {
        (void)parse_transfer_function(json, source);
      },
      py::arg("json"), py::arg("source"),
      "Raises InputError unless `json` is a valid transfer function.");
  m.def("builtin_presets", [] {
    py::list out;
    for (const PresetInfo& p : builtin_presets()) out.append(py::make_tuple(p.name, p.description));
    return out;
  });
}
