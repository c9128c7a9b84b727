// MPI ranks as a Cluster (include/clrender/mpi.hpp): bounded waits, the
// collectives the distributed session needs, and the sort-last rays'
// transport (every receive of a frame posted first, sends that do not wait).
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <clrender/error.hpp>
#include <clrender/mpi.hpp>
#include <clrender/sort_last.hpp>
#include <functional>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>
#include <thread>
#include <tuple>

#include "core/warn.hpp"

namespace clrender {
namespace {

using Clock = std::chrono::steady_clock;

double timeout_s() {
  const char* v = std::getenv("CLRENDER_MPI_TIMEOUT");
  const double t = v ? std::atof(v) : 0.0;
  return t > 0.0 ? t : 600.0;
}

// Fault injection for the tests (tests/mpi): CLRENDER_MPI_FAULT=RANK:die
// (the rank exits at the start of a frame) or RANK:stall (it never sends
// its rays on).
std::string fault_for(int rank) {
  const char* v = std::getenv("CLRENDER_MPI_FAULT");
  if (!v) return "";
  const std::string s(v);
  const std::size_t colon = s.find(':');
  if (colon == std::string::npos || std::atoi(s.substr(0, colon).c_str()) != rank) return "";
  return s.substr(colon + 1);
}

// Large messages in pieces of at most 1 GiB (MPI counts are ints).
constexpr std::size_t kChunk = std::size_t(1) << 30;

}  // namespace

bool launched_by_mpirun() {
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    if (const char* v = std::getenv(var)) return std::atoi(v) > 1;
  }
  return false;
}

struct MpiCluster::Impl final : RayTransport {
  int rank = 0, size = 1;
  bool started = false;  // MPI_Init was ours
  std::string fault;
  long long tag_limit = 32767;  // MPI_TAG_UB, at least this

  std::function<void(const std::string&)> on_abort;

  // The message to the caller's reporter (else the process-wide log), then
  // every rank ends.
  [[noreturn]] void abort_all(const std::string& message) const {
    const std::string line = "rank " + std::to_string(rank) + ": " + message;
    if (on_abort) {
      on_abort(line);
    } else {
      detail::warn(nullptr, "clrender", line);
    }
    MPI_Abort(MPI_COMM_WORLD, 1);
    std::_Exit(1);
  }

  // Waits for `request`, at most timeout_s() (none: `bounded` false);
  // sleeps between polls (from 1 us up to 0.1 ms, 1 ms unbounded): ranks
  // oversubscribing the cores must not spin while others render.
  void wait(MPI_Request& request, const std::string& what, bool bounded = true) const {
    const double limit = timeout_s();
    const Clock::time_point deadline =
        Clock::now() +
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(limit));
    int done = 0, pause_us = 1;
    const int longest = bounded ? 100 : 1000;
    for (;;) {
      MPI_Test(&request, &done, MPI_STATUS_IGNORE);
      if (done) return;
      if (bounded && Clock::now() > deadline) {
        std::ostringstream m;
        m << what << ": nothing within " << limit << " s (CLRENDER_MPI_TIMEOUT)";
        abort_all(m.str());
      }
      std::this_thread::sleep_for(std::chrono::microseconds(pause_us));
      pause_us = std::min(longest, pause_us * 2);
    }
  }

  void bcast(void* data, std::size_t bytes, int root, bool bounded) const {
    auto* p = static_cast<char*>(data);
    for (std::size_t at = 0; at < bytes; at += kChunk) {
      MPI_Request r;
      MPI_Ibcast(p + at, int(std::min(kChunk, bytes - at)), MPI_BYTE, root, MPI_COMM_WORLD, &r);
      wait(r, "a broadcast from rank " + std::to_string(root), bounded);
    }
  }

  // --- The rays of a frame ---
  using Key = std::tuple<int, int, bool>;
  struct Incoming {
    RayStates states;
    std::vector<float> compact;  // finished rays: the image's floats only
    MPI_Request request = MPI_REQUEST_NULL;
    int from = 0;
  };
  std::map<Key, Incoming> incoming;
  std::vector<std::vector<float>> sent;  // kept until their sends complete
  std::vector<MPI_Request> sends;

  static Key key_of(const RayMessage& m) { return {m.piece, m.run, m.finished}; }

  // A message's tag: (piece, run, finished) in one int. A chain has at
  // most `size` runs (one brick a rank).
  int tag_of(const RayMessage& m) const {
    const long long tag = (long long)m.piece * 2 * size + 2LL * m.run + (m.finished ? 1 : 0);
    if (tag > tag_limit) {
      abort_all("sort-last: message tag " + std::to_string(tag) + " over MPI_TAG_UB " +
                std::to_string(tag_limit) + " (an image of fewer pieces, or fewer ranks)");
    }
    return int(tag);
  }

  void begin_frame(int, std::vector<std::pair<RayMessage, RayStates>> expected) override {
    if (fault == "die") std::_Exit(3);
    incoming.clear();
    for (auto& [m, states] : expected) {
      Incoming& in = incoming[key_of(m)];
      in.states = std::move(states);
      in.from = m.from;
      float* into = in.states.data.data();
      std::size_t count = in.states.data.size();
      if (m.finished) {
        in.compact.resize(count / RayStates::kFloats * RayStates::kImageFloats);
        into = in.compact.data();
        count = in.compact.size();
      }
      MPI_Irecv(into, int(count), MPI_FLOAT, m.from, tag_of(m), MPI_COMM_WORLD, &in.request);
    }
  }

  RayStates receive(int, const RayMessage& m) override {
    const auto it = incoming.find(key_of(m));
    if (it == incoming.end()) throw Error("sort-last: a message no frame expected");
    Incoming& in = it->second;
    wait(in.request, "the rays of piece " + std::to_string(m.piece) + " from rank " +
                         std::to_string(in.from));
    RayStates s = std::move(in.states);
    if (m.finished) {
      const std::size_t pixels = s.data.size() / RayStates::kFloats;
      for (std::size_t p = 0; p < pixels; ++p) {
        std::copy_n(&in.compact[p * RayStates::kImageFloats], RayStates::kImageFloats,
                    &s.data[p * RayStates::kFloats]);
      }
    }
    incoming.erase(it);
    return s;
  }

  void send(int, int to, const RayMessage& m, RayStates states) override {
    if (fault == "stall") return;
    std::vector<float> data = std::move(states.data);
    if (m.finished) {
      // What the image keeps of each ray, kImageFloats instead of kFloats.
      const std::size_t pixels = data.size() / RayStates::kFloats;
      for (std::size_t p = 0; p < pixels; ++p) {
        std::copy_n(&data[p * RayStates::kFloats], RayStates::kImageFloats,
                    &data[p * RayStates::kImageFloats]);
      }
      data.resize(pixels * RayStates::kImageFloats);
    }
    sent.push_back(std::move(data));
    sends.emplace_back();
    MPI_Isend(sent.back().data(), int(sent.back().size()), MPI_FLOAT, to, tag_of(m),
              MPI_COMM_WORLD, &sends.back());
    // Moves what was sent (and received) while this rank was marching.
    int ignored = 0;
    MPI_Testall(int(sends.size()), sends.data(), &ignored, MPI_STATUSES_IGNORE);
  }

  void end_frame(int) override {
    for (MPI_Request& r : sends) wait(r, "a send of rays");
    sends.clear();
    sent.clear();
  }
};

MpiCluster::MpiCluster(int* argc, char*** argv, std::function<void(const std::string&)> on_abort)
    : impl_(std::make_unique<Impl>()) {
  impl_->on_abort = std::move(on_abort);
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) {
    int provided = 0;
    MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided);
    impl_->started = true;
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &impl_->rank);
  MPI_Comm_size(MPI_COMM_WORLD, &impl_->size);
  void* ub = nullptr;
  int found = 0;
  MPI_Comm_get_attr(MPI_COMM_WORLD, MPI_TAG_UB, &ub, &found);
  if (found && ub) impl_->tag_limit = *static_cast<int*>(ub);
  impl_->fault = fault_for(impl_->rank);
}

MpiCluster::~MpiCluster() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (impl_->started && !finalized) MPI_Finalize();
}

int MpiCluster::rank() const { return impl_->rank; }
int MpiCluster::size() const { return impl_->size; }

void MpiCluster::agree(const std::function<void()>& phase) {
  const int rank = impl_->rank, size = impl_->size;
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
  std::vector<double> first = {double(error.empty() ? size : rank)};
  all_reduce(first, Reduction::Min);
  const int failed = int(first[0]);
  if (failed == size) return;
  int header[2] = {int(error.size()), input};
  broadcast(header, sizeof header, failed);
  error.resize(std::size_t(header[0]));
  broadcast(error.data(), error.size(), failed);
  const std::string message = failed == 0 ? error : "rank " + std::to_string(failed) + ": " + error;
  if (header[1]) throw InputError(message);
  throw Error(message);
}

void MpiCluster::broadcast(void* data, std::size_t bytes, int root) {
  impl_->bcast(data, bytes, root, true);
}

void MpiCluster::wait_broadcast(void* data, std::size_t bytes, int root) {
  impl_->bcast(data, bytes, root, false);
}

void MpiCluster::all_reduce(std::vector<double>& values, Reduction op) {
  const MPI_Op mpi_op = op == Reduction::Min ? MPI_MIN : op == Reduction::Max ? MPI_MAX : MPI_SUM;
  std::vector<double> out(values.size());
  constexpr std::size_t kCount = std::size_t(INT_MAX) / 8;
  for (std::size_t at = 0; at < values.size(); at += kCount) {
    MPI_Request r;
    MPI_Iallreduce(values.data() + at, out.data() + at, int(std::min(kCount, values.size() - at)),
                   MPI_DOUBLE, mpi_op, MPI_COMM_WORLD, &r);
    impl_->wait(r, "a reduction over the ranks");
  }
  values = std::move(out);
}

std::vector<double> MpiCluster::gather(double value) {
  std::vector<double> all(impl_->rank == 0 ? std::size_t(impl_->size) : 0);
  MPI_Request r;
  MPI_Igather(&value, 1, MPI_DOUBLE, all.data(), 1, MPI_DOUBLE, 0, MPI_COMM_WORLD, &r);
  impl_->wait(r, "a gather to rank 0");
  return all;
}

void MpiCluster::send_bytes(const void* data, std::size_t bytes, int to) {
  const auto* p = static_cast<const char*>(data);
  for (std::size_t at = 0; at < bytes; at += kChunk) {
    MPI_Request r;
    MPI_Isend(p + at, int(std::min(kChunk, bytes - at)), MPI_BYTE, to, 1, MPI_COMM_WORLD, &r);
    impl_->wait(r, "a send to rank " + std::to_string(to));
  }
}

void MpiCluster::receive_bytes(void* data, std::size_t bytes, int from) {
  auto* p = static_cast<char*>(data);
  for (std::size_t at = 0; at < bytes; at += kChunk) {
    MPI_Request r;
    MPI_Irecv(p + at, int(std::min(kChunk, bytes - at)), MPI_BYTE, from, 1, MPI_COMM_WORLD, &r);
    impl_->wait(r, "the voxels from rank " + std::to_string(from));
  }
}

RayTransport& MpiCluster::rays() { return *impl_; }

void MpiCluster::abort(const std::string& message) { impl_->abort_all(message); }

void MpiCluster::barrier() {
  MPI_Request r;
  MPI_Ibarrier(MPI_COMM_WORLD, &r);
  impl_->wait(r, "the other ranks");
}

}  // namespace clrender
