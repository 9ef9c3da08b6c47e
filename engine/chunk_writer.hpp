// The writer node's body: one serial node for the run collects the lanes of each chunk and
// hands complete chunks to the sinks, in order per source, then gives the source room for one
// more chunk. Internal to the library.
//
// A lane's batch arrives when it has passed the lane's last stage; the lanes of one chunk, and
// the chunks of one source, arrive in any order, so the writer puts them back together by
// number. From a source's first failed chunk on nothing more of it is written, so what was
// written is a prefix of its rows.
//
// Threading: called by its serial node only. Lifetime: holds references into the run state
// and to `give_back`'s targets, which outlive the graph.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "engine/run_state.hpp"

namespace driftflow::graph {

class ChunkWriter {
 public:
  // `give_back(s)`: a chunk of source s has left the graph.
  ChunkWriter(RunState& run, const tsan::GraphMarks& marks,
              std::function<void(std::size_t)> give_back);
  void operator()(const LaneBatch& b);

 private:
  struct Pending {
    ChunkPtr chunk;
    std::size_t arrived = 0;
    bool failed = false;
  };
  void write(Chunk& c);

  RunState& run_;
  const tsan::GraphMarks& marks_;
  std::function<void(std::size_t)> give_back_;
  std::vector<std::map<std::uint64_t, Pending>> pending_;  // per source, by chunk number
  std::vector<std::uint64_t> next_seq_;                    // per source
  std::vector<bool> stopped_;                              // per source
  std::vector<const LaneModel*> models_view_;
};

}  // namespace driftflow::graph
