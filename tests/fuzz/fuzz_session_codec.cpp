// libFuzzer: the session codecs (server/api/session_codec, session_record): a creation request
// (as POST /v1/sessions reads it), a stored session record (as a server reads a row another
// version wrote, and writes it again in its own), and the event text streams send. The first byte
// picks which; the rest is the input. Refusals (InvalidArgument, a JSON parse error) are fine;
// anything else escaping, a sanitizer report, or event text that is not the JSON of its row
// (for details that are JSON, as the server stores them) is a finding.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "engine/common/error.hpp"
#include "server/api/session_codec.hpp"
#include "server/api/session_record.hpp"

using nlohmann::json;

namespace {

void require(bool ok) {
  if (!ok) std::abort();
}

// The input cut into `n` strings at NUL bytes.
std::vector<std::string> fields(const std::string& s, std::size_t n) {
  std::vector<std::string> out(n);
  std::size_t k = 0;
  for (char c : s) {
    if (c == '\0' && k + 1 < n) {
      ++k;
      continue;
    }
    out[k] += c;
  }
  return out;
}

void event_text(const std::string& input) {
  const auto f = fields(input, 6);
  asr::storage::SessionEventRow row;
  row.id = static_cast<int>(input.size());
  row.kind = f[0];
  row.from_state = f[1];
  row.to_state = f[2];
  row.message = f[3];
  row.created_at = f[4];
  row.details = f[5];
  // Details are stored by the server's own writer (write_event_details): JSON objects. Text that
  // is not one stands for a row of another writer, which the event text need not repair.
  // (A NUL ends nlohmann's input early: text with one is not a JSON text either.)
  if (row.details.find('\0') != std::string::npos || !json::accept(row.details)) row.details = "{}";
  const std::string text = asr::server::write_session_event_text(row);
  const json back = json::parse(text, nullptr, false);
  require(back.is_object() && back["id"] == row.id);
  // Strings come back as they went in where they are valid UTF-8.
  const json valid =
      json::parse(json(row.message).dump(-1, ' ', false, json::error_handler_t::replace));
  require(back["message"] == valid);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string input(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    switch (data[0] % 4) {
      case 0: {
        // A spec that reads writes a request that reads back to it (the numbers to within a
        // conversion, degrees and quaternions: the kinds and names exactly).
        const auto spec = asr::server::read_session_spec(json::parse(input));
        const auto back = asr::server::read_session_spec(asr::server::write_session_spec(spec));
        require(back.environment == spec.environment && back.categories == spec.categories &&
                back.robot.kind == spec.robot.kind && back.robot.url == spec.robot.url &&
                back.config.seed == spec.config.seed && back.config.mode == spec.config.mode);
        break;
      }
      case 1:
        (void)asr::server::read_robot_spec(json::parse(input));
        break;
      case 2: {
        const auto f = fields(input, 2);
        asr::storage::SessionRow row;
        row.id = "s-fuzz";
        row.summary = f[0];
        row.request = f[1];
        row.running = (data[0] & 4) != 0;
        if (data[0] & 8) row.outcome = "aborted";
        const auto record = asr::server::read_session_record(row);
        if (!record) break;
        // What reads is written in the current version, which reads back the same.
        asr::storage::SessionRow again = row;
        again.summary = asr::server::write_session_record(*record);
        require(asr::server::session_record_is_current(again));
        const auto back = asr::server::read_session_record(again);
        require(back && back->state.has_value() == record->state.has_value());
        require(back->spec.environment == record->spec.environment &&
                back->spec.robot.kind == record->spec.robot.kind);
        if (back->state)
          require(back->state->state == record->state->state &&
                  back->state->steps == record->state->steps &&
                  back->state->found.size() == record->state->found.size() &&
                  back->state->suspended == record->state->suspended);
        break;
      }
      default:
        event_text(input);
        break;
    }
  } catch (const json::exception&) {
  } catch (const asr::InvalidArgument&) {
  }
  return 0;
}
