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

// The direction a list is paged in: by ascending keys, or descending (newest first).
enum class PageOrder { ascending, descending };

// `items` in ascending order of `key`, each item's cursor, a string that sorts (bytewise) in that
// order; `order` pages them as they are or reversed (then `after` takes keys below the cursor).
// Returns {field: page, "next": link or null}; the link keeps the request's `order` parameter.
json page_of(const json& items, const HttpRequest& req, const std::string& field,
             const std::function<std::string(const json&)>& key,
             PageOrder order = PageOrder::ascending);

// The key of an integer id that sorts bytewise like the number.
std::string sortable_id(long long id);

}  // namespace asr::server
