#include "storage/postgres.hpp"

#include <libpq-fe.h>
#include <poll.h>

#include <charconv>
#include <memory>
#include <optional>
#include <vector>

#include "engine/common/error.hpp"

namespace asr::storage {

namespace {

// The advisory lock every write transaction holds (serialises writers like SQLite's one writer).
constexpr const char* kWriteLock = "SELECT pg_advisory_xact_lock(4281170)";

struct ResultDeleter {
  void operator()(PGresult* r) const { PQclear(r); }
};
using Result = std::unique_ptr<PGresult, ResultDeleter>;

// SQLSTATE classes: 53100 disk full; 40001 serialisation failure, 40P01 deadlock, 55P03 lock
// timeout, 57P0x the server shutting down, 08xxx the connection: retry later.
StorageError::Kind kind_of(const char* sqlstate, bool connection_lost) {
  const std::string s = sqlstate ? sqlstate : "";
  if (s == "53100") return StorageError::Kind::Full;
  if (connection_lost || s == "40001" || s == "40P01" || s == "55P03" || s.rfind("57P0", 0) == 0 ||
      s.rfind("08", 0) == 0)
    return StorageError::Kind::Busy;
  return StorageError::Kind::Other;
}

[[noreturn]] void fail(PGconn* conn, const PGresult* r, const std::string& context) {
  const char* state = r ? PQresultErrorField(r, PG_DIAG_SQLSTATE) : nullptr;
  std::string msg = r ? PQresultErrorMessage(r) : PQerrorMessage(conn);
  while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
  const bool lost = PQstatus(conn) == CONNECTION_BAD;
  throw StorageError(
      kind_of(state, lost),
      context + ": " + msg + (state ? std::string(" (SQLSTATE ") + state + ")" : ""));
}

Result check(PGconn* conn, PGresult* raw, const std::string& context) {
  Result r(raw);
  const auto status = r ? PQresultStatus(r.get()) : PGRES_FATAL_ERROR;
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) fail(conn, r.get(), context);
  return r;
}

std::string number_text(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

class PostgresStatement final : public StatementBackend {
 public:
  PostgresStatement(PostgresConnection& c, std::string_view sql)
      : c_(c), sql_(postgres_parameters(sql)) {}

  void bind_double(int i, double v) override { set(i, number_text(v), false); }
  void bind_int(int i, std::int64_t v) override { set(i, std::to_string(v), false); }
  void bind_text(int i, const std::string& v) override { set(i, v, false); }
  void bind_blob(int i, const void* data, std::size_t size) override {
    set(i, std::string(static_cast<const char*>(data), size), true);
  }
  void bind_null(int i) override { slot(i) = Param{}; }

  bool step() override {
    if (!result_) run_query();
    ++row_;
    return row_ < PQntuples(result_.get());
  }
  void reset() override {
    result_.reset();
    row_ = -1;
    params_.clear();
  }

  double column_double(int i) const override {
    const std::string_view t = text(i);
    double v = 0.0;
    std::from_chars(t.data(), t.data() + t.size(), v);
    return v;
  }
  std::int64_t column_int(int i) const override {
    const std::string_view t = text(i);
    std::int64_t v = 0;
    std::from_chars(t.data(), t.data() + t.size(), v);
    return v;
  }
  std::string column_text(int i) const override { return std::string(text(i)); }
  std::vector<unsigned char> column_blob(int i) const override;
  bool column_is_null(int i) const override {
    return !in_row(i) || PQgetisnull(result_.get(), row_, i) != 0;
  }

 private:
  struct Param {
    std::optional<std::string> value;  // nullopt: NULL
    bool binary = false;
  };
  Param& slot(int i) {
    if (i < 1 || i > 1000) throw StorageError(0, "bind: parameter " + std::to_string(i));
    if (params_.size() < static_cast<std::size_t>(i)) params_.resize(static_cast<std::size_t>(i));
    return params_[static_cast<std::size_t>(i - 1)];
  }
  void set(int i, std::string v, bool binary) { slot(i) = Param{std::move(v), binary}; }
  bool in_row(int i) const {
    return result_ && row_ >= 0 && row_ < PQntuples(result_.get()) && i >= 0 &&
           i < PQnfields(result_.get());
  }
  std::string_view text(int i) const {
    if (!in_row(i) || PQgetisnull(result_.get(), row_, i)) return {};
    return {PQgetvalue(result_.get(), row_, i),
            static_cast<std::size_t>(PQgetlength(result_.get(), row_, i))};
  }
  void run_query();

  PostgresConnection& c_;
  std::string sql_;
  std::vector<Param> params_;
  Result result_;
  int row_ = -1;
};

void PostgresStatement::run_query() {
  const std::size_t n = params_.size();
  std::vector<const char*> values(n);
  std::vector<int> lengths(n), formats(n);
  std::vector<Oid> types(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Param& p = params_[k];
    values[k] = p.value ? p.value->data() : nullptr;
    lengths[k] = p.value ? static_cast<int>(p.value->size()) : 0;
    formats[k] = p.binary ? 1 : 0;
    types[k] = p.binary ? 17 : 0;  // bytea; else inferred from the statement
  }
  result_ = check(c_.raw(),
                  PQexecParams(c_.raw(), sql_.c_str(), static_cast<int>(n), types.data(),
                               values.data(), lengths.data(), formats.data(), 0),
                  "sql '" + sql_.substr(0, 80) + "'");
  const char* changed = PQcmdTuples(result_.get());
  c_.set_changes(changed && *changed ? std::atoi(changed) : 0);
  row_ = -1;
}

std::vector<unsigned char> PostgresStatement::column_blob(int i) const {
  if (!in_row(i) || PQgetisnull(result_.get(), row_, i)) return {};
  std::size_t len = 0;
  unsigned char* raw = PQunescapeBytea(
      reinterpret_cast<const unsigned char*>(PQgetvalue(result_.get(), row_, i)), &len);
  if (!raw) throw StorageError(0, "cannot decode a bytea column");
  std::vector<unsigned char> out(raw, raw + len);
  PQfreemem(raw);
  return out;
}

}  // namespace

bool is_postgres_url(std::string_view location) {
  return location.rfind("postgresql://", 0) == 0 || location.rfind("postgres://", 0) == 0;
}

std::string redact_url(std::string_view url) {
  const auto scheme = url.find("://");
  const auto at = url.find('@');
  if (scheme == std::string_view::npos || at == std::string_view::npos || at < scheme) {
    return std::string(url);
  }
  const auto colon = url.find(':', scheme + 3);
  if (colon == std::string_view::npos || colon > at) return std::string(url);
  return std::string(url.substr(0, colon + 1)) + "***" + std::string(url.substr(at));
}

std::string postgres_parameters(std::string_view sql) {
  std::string out;
  out.reserve(sql.size());
  char quote = 0;
  for (std::size_t i = 0; i < sql.size(); ++i) {
    const char ch = sql[i];
    if (quote) {
      if (ch == quote) quote = 0;  // a doubled quote closes and reopens: the same text
    } else if (ch == '\'' || ch == '"') {
      quote = ch;
    } else if (ch == '?' && i + 1 < sql.size() && sql[i + 1] >= '0' && sql[i + 1] <= '9') {
      out += '$';
      continue;
    }
    out += ch;
  }
  return out;
}

PostgresConnection::PostgresConnection(const std::string& url) {
  // Defaults first: what the URL says overrides them.
  const char* keys[] = {"connect_timeout", "application_name", "dbname", nullptr};
  const char* values[] = {"10", "asr-server", url.c_str(), nullptr};
  conn_ = PQconnectdbParams(keys, values, 1);
  if (!conn_ || PQstatus(conn_) != CONNECTION_OK) {
    std::string msg = conn_ ? PQerrorMessage(conn_) : "out of memory";
    while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
    PQfinish(conn_);
    conn_ = nullptr;
    throw StorageError(StorageError::Kind::Busy,
                       "cannot connect to '" + redact_url(url) + "': " + msg);
  }
  PQsetNoticeProcessor(
      conn_, [](void*, const char*) {}, nullptr);
  exec(
      "SET TIME ZONE 'UTC'; SET extra_float_digits = 1; SET lock_timeout = '10s'; "
      "SET client_min_messages = warning");
}

PostgresConnection::~PostgresConnection() {
  PQfinish(conn_);
}

void PostgresConnection::exec(const std::string& sql) {
  check(conn_, PQexec(conn_, sql.c_str()), "sql failed");
}

Statement PostgresConnection::prepare(std::string_view sql) {
  return Statement(std::make_unique<PostgresStatement>(*this, sql));
}

bool PostgresConnection::in_transaction() const {
  return PQtransactionStatus(conn_) != PQTRANS_IDLE;
}

void PostgresConnection::begin(TransactionKind kind) {
  if (kind == TransactionKind::Write) {
    exec(std::string("BEGIN; ") + kWriteLock);
  } else {
    exec("BEGIN ISOLATION LEVEL REPEATABLE READ");
  }
}

void PostgresConnection::listen(const std::string& channel) {
  exec("LISTEN " + channel);
}

std::vector<std::string> PostgresConnection::wait_for_notifications(int timeout_ms) {
  std::vector<std::string> out;
  auto drain = [&] {
    while (PGnotify* n = PQnotifies(conn_)) {
      out.emplace_back(n->extra ? n->extra : "");
      PQfreemem(n);
    }
  };
  drain();
  if (!out.empty()) return out;
  pollfd fd{PQsocket(conn_), POLLIN, 0};
  if (fd.fd < 0) throw StorageError(StorageError::Kind::Busy, "the database connection is lost");
  if (::poll(&fd, 1, timeout_ms) > 0 && PQconsumeInput(conn_) == 0) {
    throw StorageError(StorageError::Kind::Busy,
                       std::string("the database connection is lost: ") + PQerrorMessage(conn_));
  }
  drain();
  return out;
}

bool PostgresConnection::broken() const {
  return PQstatus(conn_) == CONNECTION_BAD;
}

}  // namespace asr::storage
