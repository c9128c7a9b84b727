#pragma once
/// \file cluster.hpp
/// The processes of one distributed render, as the library's distributed
/// code needs them: a few collectives and the sort-last rays' traffic.
/// The library renders over any Cluster (SceneSession, sort_last.hpp); the
/// MPI one is include/clrender/mpi.hpp (the optional clrender_mpi library),
/// and threads of one process use sort_last.hpp's in-process transport.
///
/// Every collective is called by every rank, in the same order, and every
/// wait is bounded (an implementation's own limit): a rank that dies or
/// stalls ends the others with an error instead of a hang.

#include <clrender/renderer.hpp>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace clrender {

/// One message of a sort-last frame: the rays of `piece` (an index into
/// SortLastPlan::pieces) as run `run` of its chain left them, from
/// participant `from`. A piece's chain is its bricks in visibility order,
/// cut into runs of one owner; the message after the last run is
/// `finished` and goes to participant 0, which keeps only what the image
/// keeps of each ray (RayStates::kImageFloats).
struct RayMessage {
  int piece = 0;
  int run = 0;
  int from = 0;
  bool finished = false;
};

/// How a sort-last frame's rays travel between its participants (threads
/// of one process, or ranks). Per frame, each participant `me` calls
/// begin_frame once with every message it will receive, then receive and
/// send as its chains go, then end_frame. Receives block, bounded; sends do
/// not wait for their receiver.
class RayTransport {
 public:
  virtual ~RayTransport() = default;
  /// `incoming`: the messages `me` will receive this frame, each with the
  /// states it is to fill (their pixels; fresh_ray_states).
  virtual void begin_frame(int me, std::vector<std::pair<RayMessage, RayStates>> incoming) = 0;
  /// The states of `m`, one of begin_frame's messages (waits for them).
  virtual RayStates receive(int me, const RayMessage& m) = 0;
  /// Hands `states` to participant `to` as `m` (m.from == me).
  virtual void send(int me, int to, const RayMessage& m, RayStates states) = 0;
  /// Waits until every send of `me` this frame is done.
  virtual void end_frame(int me) = 0;
};

/// Element-wise reductions over the ranks.
enum class Reduction { Min, Max, Sum };

class Cluster {
 public:
  virtual ~Cluster() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;

  /// Runs `phase` on every rank; where any rank throws, every rank throws
  /// the error of the first that did (by rank), as InputError where that
  /// was one, named "rank K: ..." but for rank 0.
  virtual void agree(const std::function<void()>& phase) = 0;
  /// `bytes` of `data` from `root` to every rank.
  virtual void broadcast(void* data, std::size_t bytes, int root) = 0;
  /// The same, waiting without a bound (and without spinning): a rank idle
  /// until `root` has more work (SceneSession::follow).
  virtual void wait_broadcast(void* data, std::size_t bytes, int root) = 0;
  /// Waits until every rank is here.
  virtual void barrier() = 0;
  /// `values` reduced element-wise over the ranks, on every rank.
  virtual void all_reduce(std::vector<double>& values, Reduction op) = 0;
  /// One value from every rank, on rank 0 (by rank; empty elsewhere).
  virtual std::vector<double> gather(double value) = 0;
  /// Point to point, of any size (rank 0 sending volume boxes).
  virtual void send_bytes(const void* data, std::size_t bytes, int to) = 0;
  virtual void receive_bytes(void* data, std::size_t bytes, int from) = 0;
  /// The frames' ray traffic (participant = rank).
  virtual RayTransport& rays() = 0;
  /// A failure where the other ranks cannot hear of it (inside a frame):
  /// reports `message` as this rank's and ends every rank.
  [[noreturn]] virtual void abort(const std::string& message) = 0;
};

}  // namespace clrender
