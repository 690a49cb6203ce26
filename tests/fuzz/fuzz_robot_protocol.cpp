// libFuzzer: the robot protocol's JSON bodies (robot_adapters/protocol) as the server reads
// them from a robot-side bridge or an external robot's results. The first byte picks the reader;
// the rest is the body. A reader may refuse (InvalidArgument, a JSON parse error); anything
// else escaping, a sanitizer report, or a value its writer writes and the reader then refuses
// or reads differently is a finding.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "engine/common/error.hpp"
#include "robot_adapters/protocol/robot_protocol.hpp"

namespace rp = asr::robot_protocol;
using nlohmann::json;

namespace {

void require(bool ok) {
  if (!ok) std::abort();
}

bool same_configuration(const asr::robot::RobotConfiguration& a,
                        const asr::robot::RobotConfiguration& b) {
  return a.x == b.x && a.y == b.y && a.theta == b.theta && a.pan == b.pan && a.tilt == b.tilt;
}

void read_one(int which, const json& body) {
  switch (which % 6) {
    case 0: {
      const auto c = rp::read_capabilities(body);
      const auto again = rp::read_capabilities(rp::write_capabilities(c));
      require(rp::write_capabilities(again) == rp::write_capabilities(c));
      break;
    }
    case 1:
      (void)rp::read_state(body);
      break;
    case 2: {
      const auto goal = rp::read_move_request(body);
      require(same_configuration(rp::read_move_request(rp::write_move_request(goal)), goal));
      break;
    }
    case 3: {
      const auto m = rp::read_move_result(body);
      require(rp::write_move_result(rp::read_move_result(rp::write_move_result(m))) ==
              rp::write_move_result(m));
      break;
    }
    case 4: {
      const auto types = rp::read_detect_request(body);
      require(rp::read_detect_request(rp::write_detect_request(types)) == types);
      break;
    }
    default: {
      const auto d = rp::read_detection_result(body);
      require(rp::write_detection_result(rp::read_detection_result(
                  rp::write_detection_result(d))) == rp::write_detection_result(d));
      break;
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    read_one(data[0], json::parse(text));
  } catch (const json::exception&) {
  } catch (const asr::InvalidArgument&) {
  }
  return 0;
}
