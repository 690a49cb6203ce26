#pragma once
// Names a request body refers to: an environment, a scene category. One the database does not
// hold is the body's mistake — a 422 at the field's pointer that names the closest names the
// database does hold ("did you mean"); a 404 stays for the URL's own resource. Names are
// case-sensitive: `Gedeck` is not `gedeck`, and the hint says so.
#include <string>
#include <vector>

#include "storage/connection.hpp"

namespace asr::server {

// Throws InvalidArgument at `pointer` unless the database holds the environment `name`.
void require_environment_reference(storage::Connection& c, const std::string& name,
                                   const std::string& pointer);
// Throws InvalidArgument at `pointer` unless the database holds the scene category `name`.
void require_category_reference(storage::Connection& c, const std::string& name,
                                const std::string& pointer);

// Of `known`, the names closest to `name`: those equal to it but for case, else those within an
// edit distance of max(2, |name| / 3); at most three, nearest first, then in `known`'s order.
std::vector<std::string> closest_names(const std::string& name,
                                       const std::vector<std::string>& known);
// "<kind> '<name>' not found; did you mean 'a' or 'b'?" (or "…; none exists" without names).
std::string unknown_name_detail(const std::string& kind, const std::string& name,
                                const std::vector<std::string>& known);

}  // namespace asr::server
