// The min-max normaliser as a lane stage. Internal to the library.
#pragma once

#include <driftflow/normaliser.hpp>
#include <driftflow/stage.hpp>

namespace driftflow {

// fit: lo, hi of the (clipped) prior window, which it maps onto [-1, 1]; composes the inverse
// onto model.to_input so that outputs return to input units. process: maps each sample.
class NormaliseStage final : public LaneStage {
 public:
  void fit(LaneModel& model) override;
  void process(std::span<Sample> samples, std::uint64_t first) override;

 private:
  std::optional<Normaliser> norm_;
};

}  // namespace driftflow
