// codec/field_table.hpp: one declaration per field reads, writes and lists it.
#include <catch2/catch.hpp>

#include "codec/field_table.hpp"
#include "engine/common/error.hpp"

using namespace asr;
using json_fields::FieldTable;
using nlohmann::json;

namespace {

enum class Colour { Red, Green };
constexpr EnumNames<Colour, 2> kColours{{{{Colour::Red, "red"}, {Colour::Green, "green"}}}};

struct Inner {
  double weight = 0.5;
};
struct Settings {
  bool on = false;
  int count = 3;
  std::string name = "x";
  Colour colour = Colour::Red;
  Inner inner;
};

const FieldTable<Settings>& table() {
  static const auto t = FieldTable<Settings>()
                            .boolean(
                                "on", [](auto& s) -> auto& { return s.on; })
                            .integer(
                                "count", [](auto& s) -> auto& { return s.count; }, 0, 10)
                            .text(
                                "name", [](auto& s) -> auto& { return s.name; }, 8)
                            .choice(
                                "colour", [](auto& s) -> auto& { return s.colour; }, kColours)
                            .number(
                                "weight", [](auto& s) -> auto& { return s.inner.weight; })
                            .also("comment");
  return t;
}

}  // namespace

TEST_CASE("a field table reads what it writes, and only the fields given", "[codec]") {
  Settings s;
  table().read(json{{"count", 7}, {"colour", "green"}, {"weight", 2.5}, {"comment", "ignored"}}, "",
               s);
  CHECK(s.count == 7);
  CHECK(s.colour == Colour::Green);
  CHECK(s.inner.weight == 2.5);
  CHECK_FALSE(s.on);  // not given: kept
  CHECK(s.name == "x");
  const json written = table().write(s);
  CHECK(written ==
        json{{"on", false}, {"count", 7}, {"name", "x"}, {"colour", "green"}, {"weight", 2.5}});
  Settings back;
  table().read(written, "", back);
  CHECK(table().write(back) == written);
  CHECK(table().keys().size() == 6);
}

TEST_CASE("a field table names the bad field, and the one a typo meant", "[codec]") {
  Settings s;
  const auto pointer_of = [&](const json& body) {
    try {
      table().read(body, "/settings", s);
    } catch (const InvalidArgument& e) {
      return e.pointer() + " " + e.what();
    }
    return std::string("no error");
  };
  CHECK(pointer_of({{"count", 11}}).starts_with("/settings/count "));
  CHECK(pointer_of({{"count", 1.5}}).starts_with("/settings/count "));
  CHECK(pointer_of({{"name", "far too long"}}).starts_with("/settings/name "));
  CHECK(pointer_of({{"colour", "blue"}}).find("red or green") != std::string::npos);
  CHECK(pointer_of({{"on", "yes"}}).starts_with("/settings/on "));
  const std::string typo = pointer_of({{"cuont", 1}});
  CHECK(typo.starts_with("/settings/cuont "));
  CHECK(typo.find("did you mean 'count'?") != std::string::npos);
  CHECK(pointer_of(json::array()).starts_with("/settings "));
}
