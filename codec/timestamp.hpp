#pragma once
// The wall clock as the API and the database write it: RFC 3339 in UTC with milliseconds,
// e.g. 2026-12-18T10:27:40.123Z.
#include <string>

namespace asr::codec {

std::string utc_timestamp();

}  // namespace asr::codec
