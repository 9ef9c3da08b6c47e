// The AR(1) Kalman baseline as a lane stage. Internal to the library.
#pragma once

#include <driftflow/ar1_kalman.hpp>
#include <driftflow/stage.hpp>

namespace driftflow {

// fit: the AR(1) model of the prior window as it arrives (the paper's baseline puts this stage
// alone, on the raw prior). process: the scalar Kalman filter; a missing sample predicts only.
class Ar1KfStage final : public LaneStage {
 public:
  void fit(LaneModel& model) override;
  void process(std::span<Sample> samples, std::uint64_t first) override;

 private:
  std::optional<Ar1Kalman> kf_;
};

}  // namespace driftflow
