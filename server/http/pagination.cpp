#include "server/http/pagination.hpp"

#include <cstdio>

#include "server/http/problem.hpp"
#include "server/http/query.hpp"

namespace asr::server {

namespace {

int page_size(const HttpRequest& req) {
  const auto* v = req.query_param("limit");
  if (!v) return kDefaultPageSize;
  if (const auto n = decimal_int(*v, 1, kMaxPageSize)) return *n;
  throw HttpError(400, "limit must be an integer in 1…" + std::to_string(kMaxPageSize), "limit");
}

}  // namespace

std::string sortable_id(long long id) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%020lld", id);
  return buf;
}

json page_of(const json& items, const HttpRequest& req, const std::string& field,
             const std::function<std::string(const json&)>& key, PageOrder order) {
  const int limit = page_size(req);
  const auto* after = req.query_param("after");
  const bool descending = order == PageOrder::descending;
  const auto beyond_cursor = [&](const std::string& k) {
    return !after || (descending ? k < *after : k > *after);
  };
  json page = json::array();
  std::string last;
  bool more = false;
  const auto n = static_cast<std::ptrdiff_t>(items.size());
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const auto& item = items[static_cast<std::size_t>(descending ? n - 1 - i : i)];
    const std::string k = key(item);
    if (!beyond_cursor(k)) continue;
    if (static_cast<int>(page.size()) == limit) {
      more = true;
      break;
    }
    page.push_back(item);
    last = k;
  }
  std::string link = req.path + "?limit=" + std::to_string(limit);
  if (const auto* o = req.query_param("order")) link += "&order=" + percent_encode(*o);
  const json next = more ? json(link + "&after=" + percent_encode(last)) : json(nullptr);
  return {{field, std::move(page)}, {"next", next}};
}

}  // namespace asr::server
