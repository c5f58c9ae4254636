#include "spinner/viewer/record_sink.h"

namespace spinner::viewer {

const char* LayerName(Layer layer) {
  switch (layer) {
    case Layer::kPoses: return "poses";
    case Layer::kHorizon: return "horizon";
    case Layer::kFrames: return "frames";
    case Layer::kLioMap: return "lio_map";
    case Layer::kOccupancy: return "occupancy";
    case Layer::kPlans: return "plans";
  }
  return "unknown";
}

}  // namespace spinner::viewer
