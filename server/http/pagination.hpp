#pragma once
// Cursor pagination of the list endpoints: `limit` (1…1000, default 100) items after the cursor
// `after` (the key of the last item of the previous page), and `next`, the link to the next
// page (null on the last page).
#include <functional>
#include <string>

#include "server/http/http_server.hpp"
#include "server/http/json_io.hpp"

namespace asr::server {

constexpr int kDefaultPageSize = 100;
constexpr int kMaxPageSize = 1000;

// `items` in the list's order; `key` gives each item's cursor, a string that sorts (bytewise) in
// that order. Returns {field: page, "next": link or null}.
json page_of(const json& items, const HttpRequest& req, const std::string& field,
             const std::function<std::string(const json&)>& key);

// The key of an integer id that sorts bytewise like the number.
std::string sortable_id(long long id);

}  // namespace asr::server
