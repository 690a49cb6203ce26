#pragma once
// Typed errors of the ASR engine and the layers above it. Expected outcomes ("no scene
// recognized", "no reachable view") are result values, never exceptions; these are for
// misuse by a caller (InvalidArgument, NotFound, Conflict) and for failures of a resource
// (StorageError). The HTTP edge maps each type to one status in one table.
#include <stdexcept>
#include <stop_token>
#include <string>
#include <utility>

namespace asr {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A caller-supplied value is invalid. `pointer` is a JSON pointer (RFC 6901) into the
// request body when the value came from one, or a field name otherwise.
class InvalidArgument : public Error {
 public:
  InvalidArgument(std::string pointer, const std::string& reason)
      : Error(reason), pointer_(std::move(pointer)) {}
  const std::string& pointer() const { return pointer_; }

 private:
  std::string pointer_;
};

// A named resource does not exist.
class NotFound : public Error {
 public:
  NotFound(std::string kind, std::string name)
      : Error(kind + " '" + name + "' not found"), kind_(std::move(kind)), name_(std::move(name)) {}
  const std::string& kind() const { return kind_; }
  const std::string& name() const { return name_; }

 private:
  std::string kind_;
  std::string name_;
};

// The request conflicts with the current state (duplicate name, missing prerequisite).
class Conflict : public Error {
 public:
  using Error::Error;
};

// Work refused for now because as much is running or waiting as allowed: retry later (429).
class TooManyRunning : public Error {
 public:
  using Error::Error;
};

// The robot that work depends on did not answer or refused, naming the failure (502).
class RobotUnavailable : public Error {
 public:
  using Error::Error;
};

// Work that cannot be done now — a deadline passed, the server stops — and may succeed when
// tried again later (503).
class Unavailable : public Error {
 public:
  using Error::Error;
};

// The database failed (I/O, corruption, constraint outside the caller's control). `kind` is
// what the server answers by (507, 503, 500); the code is the backend's own (an SQLite result
// code; 0 for PostgreSQL, whose SQLSTATE is in the message).
class StorageError : public Error {
 public:
  enum class Kind { Other, Full, Busy };
  StorageError(int sqlite_code, const std::string& what)
      : Error(what), code_(sqlite_code), kind_(kind_of_sqlite(sqlite_code)) {}
  StorageError(Kind kind, const std::string& what) : Error(what), code_(0), kind_(kind) {}
  int sqlite_code() const { return code_; }
  Kind kind() const { return kind_; }

 private:
  // SQLITE_FULL (13) is a full disk; SQLITE_BUSY (5) a lock held too long.
  static Kind kind_of_sqlite(int code) {
    return (code & 0xff) == 13 ? Kind::Full : (code & 0xff) == 5 ? Kind::Busy : Kind::Other;
  }
  int code_;
  Kind kind_;
};

// Long work was asked to stop (its std::stop_token): a deadline passed, the client left, or the
// server stops. Nothing it computed is kept.
class Cancelled : public Error {
 public:
  Cancelled() : Error("the computation was stopped") {}
};

// Long loops call this where stopping leaves nothing half done.
inline void stop_if_requested(const std::stop_token& stop) {
  if (stop.stop_requested()) throw Cancelled();
}

// A value from outside quoted in a message: at most `max` bytes of it (an upload's names may be
// megabytes long; an answer never echoes more than this), cut at a character boundary.
inline std::string excerpt(const std::string& value, std::size_t max = 80) {
  if (value.size() <= max) return "'" + value + "'";
  std::size_t cut = max;
  while (cut > 0 && (static_cast<unsigned char>(value[cut]) & 0xC0) == 0x80) --cut;
  return "'" + value.substr(0, cut) + "…' (" + std::to_string(value.size()) + " bytes)";
}

}  // namespace asr
