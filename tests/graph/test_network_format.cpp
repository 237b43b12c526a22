// The network file format: a round trip, and one test per rejection the reader promises.
#include <gtest/gtest.h>

#include <filesystem>

#include "graph/network.h"
#include "pipeline/atomic_file.h"
#include "pipeline/error.h"

namespace hepaflow {
namespace {

// A root with two daughters, the first of which bifurcates again.
Network small_tree() {
  Network n;
  n.name = "small";
  n.length_unit = LengthUnit::kMillimetre;
  auto vessel = [](int id, std::optional<int> parent, std::vector<int> children, double radius) {
    Vessel v;
    v.id = id;
    v.parent = parent;
    v.children = std::move(children);
    v.length = 10.0 + id;
    v.radius_in = radius;
    v.radius_out = 0.9 * radius;
    v.radius_sd = 0.1;
    v.points = {{{0.0, 0.0, static_cast<double>(id)}, radius},
                {{1.0, 0.0, static_cast<double>(id)}, 0.9 * radius}};
    return v;
  };
  n.vessels = {vessel(0, std::nullopt, {1, 2}, 5.0), vessel(1, 0, {3, 4}, 4.0), vessel(2, 0, {}, 3.0),
               vessel(3, 1, {}, 2.0), vessel(4, 1, {}, 2.0)};
  n.vessels[2].extra["outlet"] = {{"kind", "windkessel"}};
  return n;
}

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("hepaflow-" + std::to_string(::getpid()) + "-" + name);
}

// Expects `json` to be rejected with a message containing `expected` (and the vessel, if given).
void expect_rejected(const nlohmann::json& json, const std::string& expected_item,
                     const std::string& expected) {
  try {
    network_from_json(json, "test.network.json");
    FAIL() << "accepted a network that should be rejected: " << expected;
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), "test.network.json");
    EXPECT_EQ(e.item(), expected_item) << e.what();
    EXPECT_NE(e.problem().find(expected), std::string::npos) << e.what();
  }
}

TEST(NetworkFormat, RoundTripKeepsEverything) {
  const Network original = small_tree();
  const auto file = temp_file("round.network.json");
  write_network(file, original);
  const Network read = read_network(file);
  std::filesystem::remove(file);
  ASSERT_EQ(read.vessels.size(), original.vessels.size());
  EXPECT_EQ(read.name, "small");
  EXPECT_EQ(read.length_unit, LengthUnit::kMillimetre);
  for (std::size_t i = 0; i < read.vessels.size(); ++i) {
    EXPECT_EQ(read.vessels[i].parent, original.vessels[i].parent);
    EXPECT_EQ(read.vessels[i].children, original.vessels[i].children);
    EXPECT_DOUBLE_EQ(read.vessels[i].length, original.vessels[i].length);
    EXPECT_DOUBLE_EQ(read.vessels[i].radius_out, original.vessels[i].radius_out);
    ASSERT_EQ(read.vessels[i].points.size(), 2U);
    EXPECT_DOUBLE_EQ(read.vessels[i].points[1].radius, original.vessels[i].points[1].radius);
  }
  EXPECT_EQ(read.vessels[2].extra["outlet"]["kind"], "windkessel");
  EXPECT_EQ(read.terminal_ids(), (std::vector<int>{2, 3, 4}));
}

TEST(NetworkFormat, RejectsCycles) {
  nlohmann::json j = network_to_json(small_tree());
  // 1 -> 3 -> 1 while the root still lists 1: vessel 1's parent becomes 3.
  j["vessels"][0]["children"] = {2};
  j["vessels"][1]["parent"] = 3;
  j["vessels"][3]["children"] = {1};
  expect_rejected(j, "vessel 1", "cycle");
}

TEST(NetworkFormat, RejectsSelfParent) {
  nlohmann::json j = network_to_json(small_tree());
  j["vessels"][2]["parent"] = 2;
  expect_rejected(j, "vessel 2", "own parent");
}

TEST(NetworkFormat, RejectsSeveralRoots) {
  nlohmann::json j = network_to_json(small_tree());
  j["vessels"][0]["children"] = {1};
  j["vessels"][2]["parent"] = nullptr;
  expect_rejected(j, "vessel 2", "no parent");
}

TEST(NetworkFormat, RejectsMissingParent) {
  nlohmann::json j = network_to_json(small_tree());
  j["vessels"][4]["parent"] = 17;
  expect_rejected(j, "vessel 4", "parent 17 does not exist");
}

TEST(NetworkFormat, RejectsNonPositiveLength) {
  nlohmann::json j = network_to_json(small_tree());
  j["vessels"][3]["length"] = 0.0;
  expect_rejected(j, "vessel 3", "length must be positive");
}

TEST(NetworkFormat, RejectsVesselsNoBodyHas) {
  // Over 10 m long or over 1 m in radius, whatever the unit: a unit mistake or a damaged file (issue
  // 16, found by the bad-input sweep: a 1e300 mm vessel passed `check`).
  nlohmann::json j = network_to_json(small_tree());
  j["length_unit"] = "mm";
  j["vessels"][3]["length"] = 1e300;
  expect_rejected(j, "vessel 3", "is over 10 m");
  j = network_to_json(small_tree());
  j["length_unit"] = "cm";
  j["vessels"][2]["radius_out"] = 150.0;  // 1.5 m
  expect_rejected(j, "vessel 2", "is over 1 m");
  j["length_unit"] = "mm";  // 150 mm: a wide vessel, but one
  EXPECT_NO_THROW(network_from_json(j, "test.json"));
}

TEST(NetworkFormat, RejectsNonPositiveRadius) {
  nlohmann::json j = network_to_json(small_tree());
  j["vessels"][1]["radius_in"] = -1.0;
  expect_rejected(j, "vessel 1", "radius_in must be positive");
  j = network_to_json(small_tree());
  j["vessels"][1]["radius_out"] = 0.0;
  expect_rejected(j, "vessel 1", "radius_out must be positive");
}

TEST(NetworkFormat, RejectsUnknownUnits) {
  nlohmann::json j = network_to_json(small_tree());
  j["length_unit"] = "inch";
  expect_rejected(j, "length_unit", "unknown unit 'inch'");
}

TEST(NetworkFormat, RejectsMissingFieldsAndBadJson) {
  nlohmann::json j = network_to_json(small_tree());
  j["vessels"][2].erase("radius_in");
  expect_rejected(j, "vessel 2", "missing or malformed");
  const auto file = temp_file("bad.network.json");
  write_text_atomically(file, "{\"format\": \"hepaflow-network\", ");
  EXPECT_THROW(read_network(file), Error);
  std::filesystem::remove(file);
  EXPECT_THROW(read_network(temp_file("absent.network.json")), Error);
}

TEST(NetworkFormat, RenumberBreadthFirst) {
  Network n = small_tree();
  // Scramble the ids: 0->4, 1->2, 2->0, 3->1, 4->3.
  const std::vector<int> scrambled = {4, 2, 0, 1, 3};
  for (Vessel& v : n.vessels) {
    v.id = scrambled[static_cast<std::size_t>(v.id)];
    if (v.parent) v.parent = scrambled[static_cast<std::size_t>(*v.parent)];
    for (int& c : v.children) c = scrambled[static_cast<std::size_t>(c)];
  }
  const Network renumbered = renumber_breadth_first(n, "x");
  EXPECT_NO_THROW(validate_network(renumbered, "x"));
  EXPECT_EQ(renumbered.vessels[0].children, (std::vector<int>{1, 2}));
  EXPECT_DOUBLE_EQ(renumbered.vessels[3].radius_in, 2.0);
}

// Found by fuzz/fuzz_network.cpp: inputs that escaped the reader as other exceptions (exit 3),
// undefined behaviour (a float id cast to int) or a stack overflow, each now an Error naming the file.
TEST(NetworkFormat, MalformedJsonIsAnErrorNamingTheFile) {
  const auto file = temp_file("malformed.network.json");
  const std::string head = R"({"format": "hepaflow-network", "version": 1, "length_unit": "mm", )";
  const std::string vessel =
      R"({"id": 0, "parent": null, "children": [], "length": 1, "radius_in": 1, "radius_out": 1})";
  auto expect_error = [&](const std::string& text, const std::string& item, const std::string& problem) {
    write_text_atomically(file, text);
    try {
      read_network(file);
      ADD_FAILURE() << "accepted: " << text.substr(0, 80);
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), file);
      EXPECT_EQ(e.item(), item) << e.what();
      EXPECT_NE(e.problem().find(problem), std::string::npos) << e.what();
    }
  };
  // A number beyond double is nlohmann's out_of_range, not a parse_error.
  expect_error(head + R"("vessels": [{"id": 0, "parent": null, "children": [], "length": 1e400}]})", "",
               "not valid JSON");
  expect_error(head + R"("name": 5, "vessels": [)" + vessel + "]}", "name", "must be a string");
  expect_error(R"({"format": 7})", "format", "must be a string");
  expect_error(head + R"("vessels": [{"id": 1e300, "parent": null, "children": []}]})",
               "vessel at position 0", "id must be an integer");
  expect_error(head + R"("vessels": [{"id": 0, "parent": 3.5, "children": []}]})", "vessel 0",
               "parent must be an integer");
  expect_error(head + R"("vessels": [{"id": 0, "parent": null, "children": [4294967297]}]})", "vessel 0",
               "a child must be an integer");
  expect_error(R"({"format": "hepaflow-network", "version": 18446744073709551615})", "version",
               "must be an integer");
  // 200 000 levels in a kept extra key: copying it recursed once per level and overflowed the stack.
  const std::size_t depth = 200000;
  expect_error(head + R"("vessels": [)" + vessel + R"(], "extra": )" + std::string(depth, '[') +
                   std::string(depth, ']') + "}",
               "", "nested more than 256 levels deep");
  // Nesting within the limit is kept as it was.
  write_text_atomically(file, head + R"("vessels": [)" + vessel + R"(], "extra": )" + std::string(200, '[') +
                                  std::string(200, ']') + "}");
  EXPECT_EQ(read_network(file).extra.count("extra"), 1U);
  std::filesystem::remove(file);
}

TEST(NetworkFormat, ConvertUnits) {
  const Network cm = convert_length_unit(small_tree(), LengthUnit::kCentimetre);
  EXPECT_DOUBLE_EQ(cm.vessels[0].radius_in, 0.5);
  EXPECT_DOUBLE_EQ(cm.vessels[0].length, 1.0);
}

}  // namespace
}  // namespace hepaflow
