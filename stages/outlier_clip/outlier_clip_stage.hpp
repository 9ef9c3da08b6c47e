// The outlier clip as a lane stage. Internal to the library.
#pragma once

#include <driftflow/outlier_clip.hpp>
#include <driftflow/stage.hpp>

namespace driftflow {

// fit: the k-sigma band of the prior window, which it then clamps (attached as an OutlierClip).
// process: clamps each sample in `stream` mode, passes it in `prior` mode.
class OutlierClipStage final : public LaneStage {
 public:
  explicit OutlierClipStage(const OutlierClipOptions& o) : options_(o) {}
  void fit(LaneModel& model) override;
  void process(std::span<Sample> samples, std::uint64_t first) override;

 private:
  OutlierClipOptions options_;
  std::optional<OutlierClip> clip_;
};

}  // namespace driftflow
