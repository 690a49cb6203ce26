#include "storage/connection.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>

#include "engine/common/error.hpp"

namespace asr::storage {

Transaction::Transaction(Connection& c, Kind kind) : c_(c), savepoint_(c.in_transaction()) {
  if (savepoint_) {
    c_.exec("SAVEPOINT asr_tx");
  } else {
    c_.begin(kind);
  }
}

Transaction::~Transaction() {
  if (done_) return;
  try {
    c_.exec(savepoint_ ? "ROLLBACK TO SAVEPOINT asr_tx; RELEASE SAVEPOINT asr_tx" : "ROLLBACK");
  } catch (const StorageError&) {
    // Already rolled back by the database (e.g. SQLite on a full disk, a lost connection).
  }
}

void Transaction::commit() {
  c_.exec(savepoint_ ? "RELEASE SAVEPOINT asr_tx" : "COMMIT");
  done_ = true;
}

std::string utc_now_text(double minus_seconds) {
  using namespace std::chrono;
  minus_seconds = std::clamp(minus_seconds, -1e11, 1e11);  // some 3,000 years either way
  const auto now =
      system_clock::now() - duration_cast<system_clock::duration>(duration<double>(minus_seconds));
  const auto ms = duration_cast<milliseconds>(now.time_since_epoch()).count();
  const std::time_t secs = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>(ms % 1000));
  return buf;
}

static_assert(std::endian::native == std::endian::little, "blob packing assumes little-endian");

std::vector<unsigned char> pack_doubles(const std::vector<double>& v) {
  std::vector<unsigned char> out(v.size() * sizeof(double));
  if (!v.empty()) std::memcpy(out.data(), v.data(), out.size());
  return out;
}

std::vector<double> unpack_doubles(const std::vector<unsigned char>& b) {
  std::vector<double> out(b.size() / sizeof(double));
  if (!out.empty()) std::memcpy(out.data(), b.data(), out.size() * sizeof(double));
  return out;
}

}  // namespace asr::storage
