// CRUD of the catalog: object types, scene categories, demonstrations, environments.
// Every write is one transaction (storage::Transaction), so a failed request stores nothing.
#include "engine/common/error.hpp"
#include "engine/scene/observation.hpp"
#include "server/api/app.hpp"
#include "server/api/codecs.hpp"
#include "server/http/pagination.hpp"
#include "server/http/problem.hpp"
#include "server/http/query.hpp"
#include "storage/environment_store.hpp"
#include "storage/object_type_store.hpp"
#include "storage/scene_store.hpp"

namespace asr::server {

namespace {

using storage::Transaction;

HttpResponse created(const json& body, const std::string& location) {
  auto r = json_response(201, body);
  r.headers.emplace_back("Location", location);
  return r;
}

std::int64_t parse_id(const std::string& s, const std::string& kind) {
  if (s.empty() || s.size() > 18 || s.find_first_not_of("0123456789") != std::string::npos) {
    throw NotFound(kind, s);
  }
  return std::stoll(s);
}

// ---- object types ----

void object_type_routes(App& app) {
  auto& r = app.router();
  r.add("GET", "/v1/object-types", [&app](const HttpRequest& req, const PathParams&) {
    auto c = app.db().acquire();
    json arr = json::array();
    for (const auto& t : storage::list_object_types(*c)) arr.push_back(write_object_type(t));
    return json_response(200, page_of(arr, req, "object_types",
                                      [](const json& t) { return t["type"].get<std::string>(); }));
  });
  r.add("GET", "/v1/object-types/{type}", [&app](const HttpRequest&, const PathParams& p) {
    auto c = app.db().acquire();
    auto t = storage::get_object_type(*c, p.at("type"));
    if (!t) throw NotFound("object type", p.at("type"));
    return json_response(200, write_object_type(*t));
  });
  r.add("PUT", "/v1/object-types/{type}", [&app](const HttpRequest& req, const PathParams& p) {
    const std::string& type = p.at("type");
    const json body = parse_json_body(req);
    scene::validate_identifier(type, "type");
    const auto info = read_object_type(body, type);
    auto c = app.db().acquire();
    Transaction tx(*c);
    const bool was_new = storage::put_object_type(*c, info);
    tx.commit();
    auto res = json_response(was_new ? 201 : 200, write_object_type(info));
    if (was_new) res.headers.emplace_back("Location", "/v1/object-types/" + percent_encode(type));
    return res;
  });
  // PATCH changes only the fields the body names (RFC 7396 merge patch); PUT replaces the type.
  r.add("PATCH", "/v1/object-types/{type}", [&app](const HttpRequest& req, const PathParams& p) {
    const json body = parse_json_body(req);
    auto c = app.db().acquire();
    Transaction tx(*c);
    auto current = storage::get_object_type(*c, p.at("type"));
    if (!current) throw NotFound("object type", p.at("type"));
    const auto info = patch_object_type(body, std::move(*current));
    storage::put_object_type(*c, info);
    tx.commit();
    return json_response(200, write_object_type(info));
  });
  r.add("DELETE", "/v1/object-types/{type}", [&app](const HttpRequest&, const PathParams& p) {
    auto c = app.db().acquire();
    Transaction tx(*c);
    if (!storage::delete_object_type(*c, p.at("type"))) throw NotFound("object type", p.at("type"));
    tx.commit();
    return no_content();
  });
}

// ---- scene categories and demonstrations ----

void category_routes(App& app) {
  auto& r = app.router();
  r.add("GET", "/v1/scene-categories", [&app](const HttpRequest& req, const PathParams&) {
    auto c = app.db().acquire();
    json arr = json::array();
    for (const auto& s : storage::list_categories(*c)) arr.push_back(write_category(s));
    return json_response(200, page_of(arr, req, "scene_categories",
                                      [](const json& s) { return s["name"].get<std::string>(); }));
  });
  r.add("POST", "/v1/scene-categories", [&app](const HttpRequest& req, const PathParams&) {
    const json body = parse_json_body(req);
    reject_unknown_fields(body, {"name", "description"}, "");
    const std::string name = as_string(require_field(body, "name", ""), "/name", 200);
    scene::validate_category_name(name, "/name");
    std::string description;
    if (const auto* d = optional_field(body, "description"))
      description = as_string(*d, "/description");
    auto c = app.db().acquire();
    Transaction tx(*c);
    storage::create_category(*c, name, description);
    const auto summary = storage::get_category(*c, name);
    tx.commit();
    return created(write_category(*summary), "/v1/scene-categories/" + percent_encode(name));
  });
  r.add("GET", "/v1/scene-categories/{name}", [&app](const HttpRequest&, const PathParams& p) {
    auto c = app.db().acquire();
    auto s = storage::get_category(*c, p.at("name"));
    if (!s) throw NotFound("scene category", p.at("name"));
    return json_response(200, write_category(*s));
  });
  r.add("DELETE", "/v1/scene-categories/{name}", [&app](const HttpRequest&, const PathParams& p) {
    auto c = app.db().acquire();
    Transaction tx(*c);
    if (!storage::delete_category(*c, p.at("name"))) throw NotFound("scene category", p.at("name"));
    tx.commit();
    return no_content();
  });
}

void demonstration_routes(App& app) {
  auto& r = app.router();
  r.add(
      "POST", "/v1/scene-categories/{name}/demonstrations",
      [&app](const HttpRequest& req, const PathParams& p) {
        const std::string& name = p.at("name");
        // Unknown category before the body: a 404 says more than a field error.
        {
          auto c = app.db().acquire();
          storage::require_category(*c, name);
        }
        auto [snapshots, source] = read_demonstration_body(req);
        auto c = app.db().acquire();
        Transaction tx(*c);
        const auto cat = storage::require_category(*c, name);
        const auto id = storage::add_demonstration(*c, cat, snapshots, source);
        const auto summary = storage::get_demonstration_summary(*c, name, id);
        tx.commit();
        return created(write_demonstration(*summary), "/v1/scene-categories/" +
                                                          percent_encode(name) +
                                                          "/demonstrations/" + std::to_string(id));
      },
      kDemonstrationBodyLimit);
  r.add("GET", "/v1/scene-categories/{name}/demonstrations",
        [&app](const HttpRequest& req, const PathParams& p) {
          auto c = app.db().acquire();
          Transaction tx(*c, Transaction::Kind::Read);
          storage::require_category(*c, p.at("name"));
          json arr = json::array();
          for (const auto& d : storage::list_demonstrations(*c, p.at("name"))) {
            arr.push_back(write_demonstration(d));
          }
          return json_response(200, page_of(arr, req, "demonstrations", [](const json& d) {
                                 return sortable_id(d["id"].get<long long>());
                               }));
        });
  r.add("GET", "/v1/scene-categories/{name}/demonstrations/{id}",
        [&app](const HttpRequest&, const PathParams& p) {
          auto c = app.db().acquire();
          Transaction tx(*c, Transaction::Kind::Read);
          storage::require_category(*c, p.at("name"));
          const auto id = parse_id(p.at("id"), "demonstration");
          auto s = storage::get_demonstration_summary(*c, p.at("name"), id);
          if (!s) throw NotFound("demonstration", p.at("id"));
          json out = write_demonstration(*s);
          out["snapshots"] = write_snapshots(storage::load_snapshots(*c, id));
          return json_response(200, out);
        });
  r.add("DELETE", "/v1/scene-categories/{name}/demonstrations/{id}",
        [&app](const HttpRequest&, const PathParams& p) {
          auto c = app.db().acquire();
          Transaction tx(*c);
          storage::require_category(*c, p.at("name"));
          const auto id = parse_id(p.at("id"), "demonstration");
          if (!storage::delete_demonstration(*c, p.at("name"), id)) {
            throw NotFound("demonstration", p.at("id"));
          }
          tx.commit();
          return no_content();
        });
}

// ---- environments ----

void environment_routes(App& app) {
  auto& r = app.router();
  r.add("GET", "/v1/environments", [&app](const HttpRequest& req, const PathParams&) {
    auto c = app.db().acquire();
    json arr = json::array();
    for (const auto& e : storage::list_environments(*c))
      arr.push_back(write_environment_summary(e));
    return json_response(200, page_of(arr, req, "environments",
                                      [](const json& e) { return e["name"].get<std::string>(); }));
  });
  r.add("GET", "/v1/environments/{name}", [&app](const HttpRequest& req, const PathParams& p) {
    const bool with_cells = query_flag(req, "cells", true);
    auto c = app.db().acquire();
    Transaction tx(*c, Transaction::Kind::Read);
    auto env = storage::get_environment(*c, p.at("name"));
    if (!env) throw NotFound("environment", p.at("name"));
    return json_response(200, write_environment(*env, with_cells));
  });
  r.add(
      "PUT", "/v1/environments/{name}",
      [&app](const HttpRequest& req, const PathParams& p) {
        const std::string& name = p.at("name");
        const json body = parse_json_body(req);
        scene::validate_identifier(name, "name");
        const auto env = read_environment(body, name);
        auto c = app.db().acquire();
        Transaction tx(*c);
        const bool was_new = storage::put_environment(*c, env);
        storage::EnvironmentSummary summary;
        for (const auto& s : storage::list_environments(*c)) {
          if (s.name == name) summary = s;
        }
        tx.commit();
        auto res = json_response(was_new ? 201 : 200, write_environment_summary(summary));
        if (was_new)
          res.headers.emplace_back("Location", "/v1/environments/" + percent_encode(name));
        return res;
      },
      kEnvironmentBodyLimit);
  r.add("DELETE", "/v1/environments/{name}", [&app](const HttpRequest&, const PathParams& p) {
    auto c = app.db().acquire();
    Transaction tx(*c);
    if (!storage::delete_environment(*c, p.at("name"))) throw NotFound("environment", p.at("name"));
    tx.commit();
    return no_content();
  });
}

}  // namespace

void register_catalog_routes(App& app) {
  object_type_routes(app);
  category_routes(app);
  demonstration_routes(app);
  environment_routes(app);
  auto& r = app.router();
  for (const char* list : {"/v1/object-types", "/v1/scene-categories",
                           "/v1/scene-categories/{name}/demonstrations", "/v1/environments"})
    r.route("GET", list).with_query({"limit", "after"});
  r.route("GET", "/v1/environments/{name}").with_query({"cells"});
}

}  // namespace asr::server
