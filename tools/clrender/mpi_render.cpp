#include "mpi_render.hpp"

#include <mpi.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <clrender/error.hpp>
#include <clrender/renderer.hpp>
#include <clrender/sort_last.hpp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>

namespace clrender::cli {
namespace {

using Clock = std::chrono::steady_clock;


// The ranks mpirun (OpenMPI) or a PMI launcher (MPICH, Slurm) started.
int launched_ranks() {
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    if (const char* v = std::getenv(var)) return std::max(1, std::atoi(v));
  }
  return 1;
}

double timeout_s() {
  const char* v = std::getenv("CLRENDER_MPI_TIMEOUT");
  const double t = v ? std::atof(v) : 0.0;
  return t > 0.0 ? t : 600.0;
}

// Fault injection for the tests (tests/mpi/test_mpi.py):
// CLRENDER_MPI_FAULT=RANK:die (the rank exits at the start of the march)
// or RANK:stall (it never sends its rays on).
std::string fault_for(int rank) {
  const char* v = std::getenv("CLRENDER_MPI_FAULT");
  if (!v) return "";
  const std::string s(v);
  const std::size_t colon = s.find(':');
  if (colon == std::string::npos || std::atoi(s.substr(0, colon).c_str()) != rank) return "";
  return s.substr(colon + 1);
}

// A rank that fails where the others cannot hear of it (in the march):
// its error, then every rank ends.
[[noreturn]] void abort_all(int rank, const std::string& message) {
  std::fprintf(stderr, "clrender: rank %d: %s\n", rank, message.c_str());
  std::fflush(stderr);
  MPI_Abort(MPI_COMM_WORLD, 1);
  std::_Exit(1);
}

// Waits for `request`, at most timeout_s(); past it, every rank ends.
// Sleeps between polls (from 1 us up to 0.1 ms): ranks oversubscribing the
// cores must not spin while others render.
void wait_bounded(MPI_Request& request, int rank, const std::string& what) {
  const double limit = timeout_s();
  const Clock::time_point deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(limit));
  int done = 0;
  int pause_us = 1;
  for (;;) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    if (Clock::now() > deadline) {
      std::ostringstream m;
      m << what << ": nothing within " << limit << " s (CLRENDER_MPI_TIMEOUT)";
      abort_all(rank, m.str());
    }
    std::this_thread::sleep_for(std::chrono::microseconds(pause_us));
    pause_us = std::min(100, pause_us * 2);
  }
}

// Collectives with bounded waits (a rank that hangs before one must not
// hang the others).
void allreduce(const void* in, void* out, int count, MPI_Datatype type, MPI_Op op, int rank) {
  MPI_Request r;
  MPI_Iallreduce(in, out, count, type, op, MPI_COMM_WORLD, &r);
  wait_bounded(r, rank, "a reduction over the ranks");
}

void broadcast(void* data, int count, MPI_Datatype type, int root, int rank) {
  MPI_Request r;
  MPI_Ibcast(data, count, type, root, MPI_COMM_WORLD, &r);
  wait_bounded(r, rank, "a broadcast from rank " + std::to_string(root));
}

void barrier(int rank) {
  MPI_Request r;
  MPI_Ibarrier(MPI_COMM_WORLD, &r);
  wait_bounded(r, rank, "the other ranks");
}

// Runs `phase` on every rank; where any rank throws, every rank throws the
// error of the first that did (by rank), named "rank K: ..." but for 0.
void agree(int rank, int size, const std::function<void()>& phase) {
  std::string error;
  int input = 0;
  try {
    phase();
  } catch (const InputError& e) {
    error = *e.what() ? e.what() : "input error";
    input = 1;
  } catch (const std::exception& e) {
    error = *e.what() ? e.what() : "error";
  }
  const int mine = error.empty() ? size : rank;
  int first = size;
  allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, rank);
  if (first == size) return;
  int header[2] = {int(error.size()), input};
  broadcast(header, 2, MPI_INT, first, rank);
  error.resize(std::size_t(header[0]));
  broadcast(error.data(), header[0], MPI_CHAR, first, rank);
  const std::string message = first == 0 ? error : "rank " + std::to_string(first) + ": " + error;
  if (header[1]) throw InputError(message);
  throw Error(message);
}

// Large messages in pieces of at most 1 GiB (MPI counts are ints).
constexpr std::size_t kPiece = std::size_t(1) << 30;

void send_bytes(const std::byte* data, std::size_t size, int to, int tag) {
  for (std::size_t at = 0; at < size; at += kPiece) {
    MPI_Send(data + at, int(std::min(kPiece, size - at)), MPI_BYTE, to, tag, MPI_COMM_WORLD);
  }
}

void receive_bytes(std::byte* data, std::size_t size, int from, int tag, int rank) {
  for (std::size_t at = 0; at < size; at += kPiece) {
    MPI_Request r;
    MPI_Irecv(data + at, int(std::min(kPiece, size - at)), MPI_BYTE, from, tag, MPI_COMM_WORLD,
              &r);
    wait_bounded(r, rank, "the voxels from rank " + std::to_string(from));
  }
}

Volume part_from(const VolumeGrid& g, VoxelBox box, std::vector<std::byte> bytes) {
  auto block = std::make_shared<const std::vector<std::byte>>(std::move(bytes));
  return Volume::part(g.dims, g.spacing, g.origin, g.type, box,
                      std::shared_ptr<const std::byte>(block, block->data()), block->size());
}

// The finished rays go to rank 0 as what the image keeps of them: a
// state's leading floats (RGBA, depth and the blend value), kFinished a
// pixel instead of the state's kFloats.
constexpr std::size_t kFinished = RayStates::kImageFloats;

std::vector<float> finished_pixels(const RayStates& s) {
  const std::size_t pixels = s.data.size() / RayStates::kFloats;
  std::vector<float> out(pixels * kFinished);
  for (std::size_t p = 0; p < pixels; ++p) {
    const float* q = &s.data[p * RayStates::kFloats];
    std::copy(q, q + kFinished, &out[p * kFinished]);
  }
  return out;
}

void store_finished(const std::vector<float>& f, const SortLastPlan::Piece& piece, Image& image) {
  const int columns = piece.x1 - piece.x0;
  for (int y = piece.y0; y < piece.y1; ++y) {
    for (int x = piece.x0; x < piece.x1; ++x) {
      const std::size_t p = std::size_t(y) * image.width + x;
      const float* o = &f[(std::size_t(y - piece.y0) * columns + (x - piece.x0)) * kFinished];
      std::copy(o, o + 4, &image.rgba[4 * p]);
      image.depth[p] = o[RayStates::kDepth];
      if (!image.value.empty()) image.value[p] = o[RayStates::kValue];
    }
  }
}

double peak_resident_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // kB on Linux
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

MpiSession::MpiSession(int* argc, char*** argv) {
  if (launched_ranks() <= 1) return;
  MPI_Init(argc, argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  if (rank_ > 0) {
    // Errors every rank meets alike (flags, files) are rank 0's to print.
    static std::ostringstream quiet;
    cerr_ = std::cerr.rdbuf(quiet.rdbuf());
  }
}

MpiSession::~MpiSession() {
  if (cerr_) std::cerr.rdbuf(cerr_);
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (initialised) MPI_Finalize();
}

void render_distributed(const Scene& scene, MpiSession& session,
                        const std::function<void(const Image&)>& write_on_rank0) {
  const int rank = session.rank(), size = session.size();
  const RenderSettings& settings = scene.settings;
  if (settings.field_evaluation != FieldEvaluation::Grid) {
    throw InputError("field-evaluation: with mpirun, only 'grid' (each rank holds voxels)");
  }
  // The grid, the bricks (one a rank) and this rank's box of voxels.
  std::optional<VolumeGrid> grid_info;
  std::optional<Volume> whole;  // rank 0, where the format has no box reads
  glm::ivec3 grid(1);
  VoxelBox box;
  agree(rank, size, [&] {
    grid_info = volume_grid(scene);
    if (!grid_info && rank == 0) {
      whole = load_volume(scene);
      grid_info = VolumeGrid{whole->dims(), whole->spacing(), whole->origin(), whole->type()};
    }
  });
  int geometry_i[4] = {0, 0, 0, 0};
  double geometry_d[6] = {0, 0, 0, 0, 0, 0};
  if (rank == 0) {
    geometry_i[0] = grid_info->dims.x;
    geometry_i[1] = grid_info->dims.y;
    geometry_i[2] = grid_info->dims.z;
    geometry_i[3] = int(grid_info->type);
    for (int a = 0; a < 3; ++a) {
      geometry_d[a] = grid_info->spacing[a];
      geometry_d[3 + a] = grid_info->origin[a];
    }
  }
  broadcast(geometry_i, 4, MPI_INT, 0, rank);
  broadcast(geometry_d, 6, MPI_DOUBLE, 0, rank);
  int scatter = whole ? 1 : 0;
  broadcast(&scatter, 1, MPI_INT, 0, rank);
  // A built-in field's grid keeps naming its field (its default transfer
  // function depends on it).
  int field = whole && whole->field() ? int(whole->field()->kind) : -1;
  broadcast(&field, 1, MPI_INT, 0, rank);
  const VolumeGrid g{{geometry_i[0], geometry_i[1], geometry_i[2]},
                     {geometry_d[0], geometry_d[1], geometry_d[2]},
                     {geometry_d[3], geometry_d[4], geometry_d[5]},
                     VoxelType(geometry_i[3])};
  agree(rank, size, [&] {
    const glm::ivec3 asked = scene.tuning.bricks;
    if (asked != glm::ivec3(1)) {
      const long long n = (long long)asked.x * asked.y * asked.z;
      if (n != size) {
        throw InputError("bricks: " + std::to_string(asked.x) + "," + std::to_string(asked.y) +
                         "," + std::to_string(asked.z) + " is " + std::to_string(n) +
                         " bricks for " + std::to_string(size) +
                         " ranks (with mpirun, one brick a rank)");
      }
      grid = asked;
    } else {
      grid = sort_last_grid(g.dims, size);
    }
    box = sort_last_box(g.dims, g.spacing, settings, grid, rank);
  });

  // Each rank's voxels: its own offset reads, or sent by rank 0.
  std::optional<Volume> part;
  agree(rank, size, [&] {
    if (!scatter) part = load_volume_part(scene, box);
  });
  if (scatter) {
    std::vector<std::byte> received;
    if (rank == 0) {
      for (int r = 1; r < size; ++r) {
        const Volume theirs = whole->crop(sort_last_box(g.dims, g.spacing, settings, grid, r));
        send_bytes(theirs.bytes().data(), theirs.bytes().size(), r, 1);
      }
    } else {
      received.resize(std::size_t(box.dims.x) * box.dims.y * box.dims.z * voxel_size(g.type));
      receive_bytes(received.data(), received.size(), 0, 1, rank);
    }
    agree(rank, size, [&] {
      part = rank == 0 ? whole->crop(box) : part_from(g, box, std::move(received));
    });
    whole.reset();
  }

  // The whole's value range and block ranges, from every part's.
  const BlockRanges& mine = part->block_ranges();
  auto blocks = std::make_shared<BlockRanges>();
  blocks->dims = mine.dims;
  blocks->lo.resize(mine.lo.size());
  blocks->hi.resize(mine.hi.size());
  allreduce(mine.lo.data(), blocks->lo.data(), int(mine.lo.size()), MPI_FLOAT, MPI_MIN, rank);
  allreduce(mine.hi.data(), blocks->hi.data(), int(mine.hi.size()), MPI_FLOAT, MPI_MAX, rank);
  const double range[2] = {-part->value_min(), part->value_max()};  // -min: one reduction
  double whole_range[2];
  allreduce(range, whole_range, 2, MPI_DOUBLE, MPI_MAX, rank);
  const double lo = -whole_range[0], hi = whole_range[1];
  const Volume volume = part->with_ranges(
      lo, hi, blocks,
      field < 0 ? std::nullopt : std::optional(ProceduralField{FieldKind(field)}));
  part.reset();

  // One device a rank, the first the scene names.
  std::vector<Device> devices;
  std::unique_ptr<Renderer> renderer;
  SortLastPlan plan;
  RenderTuning tuning = scene.tuning;
  tuning.bricks = grid;
  agree(rank, size, [&] {
    const TransferFunction tf = load_transfer_function(scene, volume);
    devices = open_devices(scene);
    renderer = std::make_unique<Renderer>(devices[0]);
    renderer->set_volume(volume);
    renderer->set_transfer_function(tf);
    plan = plan_sort_last(volume, scene.camera, settings, grid);
  });

  // One frame: each piece's rays go from brick to brick (rank to rank) in
  // visibility order, and from the last to rank 0. Tags: the piece (to the
  // next brick), pieces + piece (to rank 0).
  const int pieces = int(plan.pieces.size());
  const std::string fault = fault_for(rank);
  struct Timing {
    double march_ms = 0.0, wait_ms = 0.0;
    std::uint64_t samples = 0, bytes_sent = 0;
  };
  const auto frame = [&](Image* image) {
    Timing t;
    if (fault == "die") std::_Exit(3);
    try {
      renderer->begin_march(scene.camera, settings, tuning, {rank});
    } catch (const std::exception& e) {
      abort_all(rank, e.what());
    }
    // Every receive of the frame is posted first, so that each message
    // moves whenever both ranks are in MPI (a rank marching makes no MPI
    // calls: a receive posted late held its sender's data back).
    struct Incoming {
      int piece, from;
      RayStates states;
      MPI_Request request = MPI_REQUEST_NULL;
    };
    std::vector<Incoming> incoming;
    incoming.reserve(2 * std::size_t(pieces));
    // Per piece: the incoming rays from the brick in front of this rank's,
    // and (rank 0) the finished rays from the chain's last rank.
    std::vector<int> from_front(std::size_t(pieces), -1), finished(std::size_t(pieces), -1);
    const auto post = [&](int j, int from, int tag, std::vector<int>& index) {
      index[std::size_t(j)] = int(incoming.size());
      incoming.push_back({j, from, fresh_ray_states(settings.width, plan.pieces[std::size_t(j)])});
      Incoming& in = incoming.back();
      if (&index == &finished) {
        in.states.data.resize(in.states.data.size() / RayStates::kFloats * kFinished);
      }
      MPI_Irecv(in.states.data.data(), int(in.states.data.size()), MPI_FLOAT, from, tag,
                MPI_COMM_WORLD, &in.request);
    };
    for (int j = 0; j < pieces; ++j) {
      const std::vector<int>& chain = plan.pieces[std::size_t(j)].bricks;
      const auto at = std::find(chain.begin(), chain.end(), rank);
      if (at != chain.end() && at != chain.begin()) post(j, *(at - 1), j, from_front);
      if (rank == 0 && !chain.empty() && chain.back() != 0) {
        post(j, chain.back(), pieces + j, finished);
      }
    }
    const auto receive = [&](int j, const std::vector<int>& index) -> RayStates& {
      Incoming& in = incoming[std::size_t(index[std::size_t(j)])];
      const Clock::time_point w = Clock::now();
      wait_bounded(in.request, rank,
                   "the rays of piece " + std::to_string(j) + " from rank " +
                       std::to_string(in.from));
      t.wait_ms += std::chrono::duration<double, std::milli>(Clock::now() - w).count();
      return in.states;
    };
    std::vector<RayStates> sent;  // kept until their sends complete
    sent.reserve(std::size_t(pieces));
    std::vector<MPI_Request> sends;
    sends.reserve(std::size_t(pieces));
    for (int j = 0; j < pieces; ++j) {
      const SortLastPlan::Piece& piece = plan.pieces[std::size_t(j)];
      const std::vector<int>& chain = piece.bricks;
      const auto at = std::find(chain.begin(), chain.end(), rank);
      if (at == chain.end()) continue;
      RayStates s = at == chain.begin() ? fresh_ray_states(settings.width, piece)
                                        : std::move(receive(j, from_front));
      const Clock::time_point m = Clock::now();
      try {
        renderer->march(s);
      } catch (const std::exception& e) {
        abort_all(rank, e.what());
      }
      t.march_ms += std::chrono::duration<double, std::milli>(Clock::now() - m).count();
      t.samples += renderer->last_stats().samples;
      if (fault == "stall") continue;
      const bool last = at + 1 == chain.end();
      if (last && rank == 0) {
        store_ray_states(s, *image);
        continue;
      }
      if (last) s.data = finished_pixels(s);
      sent.push_back(std::move(s));
      sends.emplace_back();
      MPI_Isend(sent.back().data.data(), int(sent.back().data.size()), MPI_FLOAT,
                last ? 0 : *(at + 1), last ? pieces + j : j, MPI_COMM_WORLD, &sends.back());
      t.bytes_sent += sent.back().data.size() * sizeof(float);
      // Moves what was sent (and received) while this rank was marching.
      int ignored = 0;
      MPI_Testall(int(sends.size()), sends.data(), &ignored, MPI_STATUSES_IGNORE);
    }
    if (rank == 0) {
      // Every piece's final rays: from its chain's last rank, or none met
      // any brick (misses).
      for (int j = 0; j < pieces; ++j) {
        const std::vector<int>& chain = plan.pieces[std::size_t(j)].bricks;
        if (!chain.empty() && chain.back() == 0) continue;  // stored above
        if (chain.empty()) {
          store_ray_states(fresh_ray_states(settings.width, plan.pieces[std::size_t(j)]), *image);
        } else {
          store_finished(receive(j, finished).data, plan.pieces[std::size_t(j)], *image);
        }
      }
    }
    for (MPI_Request& r : sends) wait_bounded(r, rank, "a send of rays");
    return t;
  };

  Image image(settings.width, settings.height);
  if (settings.blend != Blend::Composite) image.value.assign(image.rgba.size() / 4, NAN);
  image.depth.assign(image.rgba.size() / 4, INFINITY);
  barrier(rank);
  frame(&image);  // also builds the programs
  if (scene.output.frames > 0) {
    std::vector<double> wall, march_max, wait_max;
    std::uint64_t samples = 0, bytes = 0;
    for (int f = 0; f < scene.output.frames; ++f) {
      barrier(rank);
      const Clock::time_point t0 = Clock::now();
      const Timing t = frame(&image);
      double values[2] = {t.march_ms, t.wait_ms}, maxima[2];
      allreduce(values, maxima, 2, MPI_DOUBLE, MPI_MAX, rank);
      wall.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      march_max.push_back(maxima[0]);
      wait_max.push_back(maxima[1]);
      unsigned long long mine_counts[2] = {t.samples, t.bytes_sent}, sums[2];
      allreduce(mine_counts, sums, 2, MPI_UNSIGNED_LONG_LONG, MPI_SUM, rank);
      samples = sums[0];
      bytes = sums[1];
    }
    // Every rank's peak memory, against its share of the volume.
    const double mb = peak_resident_mb();
    std::vector<double> peaks(static_cast<std::size_t>(size));
    MPI_Request gathered;
    MPI_Igather(&mb, 1, MPI_DOUBLE, peaks.data(), 1, MPI_DOUBLE, 0, MPI_COMM_WORLD, &gathered);
    wait_bounded(gathered, rank, "the ranks' memory");
    if (rank == 0) {
      const double wall_med = median(wall);
      nlohmann::json j = {
          {"ranks", size},
          {"bricks", {grid.x, grid.y, grid.z}},
          {"frames", scene.output.frames},
          {"wall_ms_median", wall_med},
          {"march_ms_max_median", median(march_max)},
          {"wait_ms_max_median", median(wait_max)},
          {"samples", samples},
          {"msamples_per_s", double(samples) / (wall_med * 1e3)},
          {"bytes_sent_per_frame", bytes},
          {"pieces", pieces},
          {"width", settings.width},
          {"height", settings.height},
          {"volume_bytes",
           double(g.dims.x) * g.dims.y * g.dims.z * double(voxel_size(g.type))},
          {"peak_resident_mb", peaks},
          {"box_reads", !scatter},
          {"volume", scene.volume.spec}};
      std::cout << j.dump() << std::endl;
    }
  }
  agree(rank, size, [&] {
    if (rank == 0) write_on_rank0(image);
  });
}

}  // namespace clrender::cli
