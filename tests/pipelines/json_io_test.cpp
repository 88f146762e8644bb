// The grasp JSON reader and writer: the JSON Lines fast path against the nlohmann path (same grasp
// bit for bit, or the same error), the quality line writer against nlohmann's dump, and the
// contact-model keys.

#include "raygrasp/pipelines/json_io.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp {
namespace {

using nlohmann::json;

// The reference: nlohmann's parser, then graspFromJson.
bool reference(const std::string& line, Grasp* g, std::string* err) {
  try {
    json j;
    try {
      j = json::parse(line);
    } catch (const json::exception& e) {
      throw InputError("src: malformed JSON (" + std::string(e.what()) + ")");
    }
    *g = graspFromJson(j, "src");
    return true;
  } catch (const InputError& e) {
    *err = e.what();
    return false;
  }
}

bool fast(const std::string& line, Grasp* g, std::string* err) {
  try {
    *g = graspFromJsonLine(line, "src");
    return true;
  } catch (const InputError& e) {
    *err = e.what();
    return false;
  }
}

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expectSameGrasp(const Grasp& a, const Grasp& b, const std::string& line) {
  SCOPED_TRACE(line);
  ASSERT_EQ(a.contacts.size(), b.contacts.size());
  EXPECT_TRUE(same(a.friction, b.friction));
  EXPECT_TRUE(same(a.torque_scale, b.torque_scale));
  EXPECT_TRUE(same(a.torsional_friction_m, b.torsional_friction_m));
  EXPECT_EQ(a.contact_model, b.contact_model);
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(same(a.torque_origin[k], b.torque_origin[k]));
  for (size_t i = 0; i < a.contacts.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(same(a.contacts[i].position[k], b.contacts[i].position[k])) << i << " " << k;
      EXPECT_TRUE(same(a.contacts[i].normal[k], b.contacts[i].normal[k])) << i << " " << k;
    }
    EXPECT_EQ(a.contacts[i].model, b.contacts[i].model);
    EXPECT_EQ(a.contacts[i].torsional_friction_m.has_value(), b.contacts[i].torsional_friction_m.has_value());
    if (a.contacts[i].torsional_friction_m && b.contacts[i].torsional_friction_m) {
      EXPECT_TRUE(same(*a.contacts[i].torsional_friction_m, *b.contacts[i].torsional_friction_m));
    }
  }
}

void expectSameOutcome(const std::string& line) {
  Grasp a, b;
  std::string ea, eb;
  const bool ra = reference(line, &a, &ea), rb = fast(line, &b, &eb);
  ASSERT_EQ(ra, rb) << line << "\nreference: " << ea << "\nfast: " << eb;
  if (ra)
    expectSameGrasp(a, b, line);
  else
    EXPECT_EQ(ea, eb) << line;
}

const std::vector<std::string> kLines = {
    R"({"friction":0.5,"contacts":[{"position":[1,0,0],"normal":[1,0,0]},{"position":[-1,0,0],"normal":[-1,0,0]},{"position":[0,1,0],"normal":[0,1,0]}]})",
    R"(  { "friction" : 5e-1 , "torque_scale":20.0, "torque_origin":[-0, -0.0, 1E-3], "contacts" : [ {"normal":[0.1,0.2,0.97],"position":[0.001,-2.5e-2,1]}, {"position":[-1,0,0],"normal":[-1,0,0], "extra":{"a":[1,2,{"b":null}],"c":true}} ], "note":"plain text", "list":[], "obj":{} }  )",
    R"({"friction":0.3,"contact_model":"soft","torsional_friction":0.002,"contacts":[{"position":[0.05,0,0],"normal":[1,0,0]},{"position":[-0.05,0,0],"normal":[-1,0,0],"contact_model":"point"}]})",
    R"({"friction":0.3,"contacts":[{"position":[0.05,0,0],"normal":[1,0,0],"contact_model":"soft","torsional_friction":0.001},{"position":[-0.05,0,0],"normal":[-1,0,0]}]})",
    R"({"friction":0.7,"torque_scale":12345678901234567890,"contacts":[{"position":[0.1234567890123456789,9007199254740993,-1e-300],"normal":[1,2,3]},{"position":[3,2,1],"normal":[-1,-2,-3]}]})",
    // Not for the fast path (escapes, non-ASCII, duplicates, unknown model, subnormal): same result anyway.
    R"({"fri\u0063tion":0.5,"contacts":[{"position":[1,0,0],"normal":[1,0,0]},{"position":[-1,0,0],"normal":[-1,0,0]}]})",
    "{\"friction\":0.5,\"name\":\"b\xc3\xa9"
    "cher\",\"contacts\":[{\"position\":[1,0,0],\"normal\":[1,0,0]},{\"position\":[-1,0,0],\"normal\":[-1,0,0]}]}",
    R"({"friction":0.5,"friction":0.6,"contacts":[{"position":[1,0,0],"normal":[1,0,0]},{"position":[-1,0,0],"normal":[-1,0,0]}]})",
    R"({"friction":0.5,"contact_model":"Soft","torsional_friction":0.01,"contacts":[{"position":[1,0,0],"normal":[1,0,0]},{"position":[-1,0,0],"normal":[-1,0,0]}]})",
    R"({"friction":0.5,"contacts":[{"position":[1,0,0],"normal":[1e-310,1,0]},{"position":[-1,0,0],"normal":[-1,0,0]}]})",
    // Errors: each must be the nlohmann path's.
    R"({"friction":0.5,"contact_model":"soft","contacts":[{"position":[1,0,0],"normal":[1,0,0]},{"position":[-1,0,0],"normal":[-1,0,0]}]})",
    R"({"friction":0.5,"contact_model":"rigid","contacts":[{"position":[1,0,0],"normal":[1,0,0]},{"position":[-1,0,0],"normal":[-1,0,0]}]})",
    R"({"friction":0.5,"contact_model":"soft","torsional_friction":-1,"contacts":[{"position":[1,0,0],"normal":[1,0,0]},{"position":[-1,0,0],"normal":[-1,0,0]}]})",
    R"({"friction":0.5,"torsional_friction":"big","contacts":[{"position":[1,0,0],"normal":[1,0,0]},{"position":[-1,0,0],"normal":[-1,0,0]}]})",
    R"({"friction":0.5,"contacts":[{"position":[1,0,0],"normal":[1,0,0],"torsional_friction":1e999},{"position":[-1,0,0],"normal":[-1,0,0]}]})",
    R"({"friction":0.5,"contacts":[{"position":[1,0,0]},{"position":[-1,0,0],"normal":[-1,0,0]}]})",
    R"({"friction":0.5,"contacts":[{"position":[1,0,0],"normal":[1,0,0]},{"position":[-1,0,0],"normal":[-1,0,0]},]})",
    R"({"friction":01,"contacts":[]})",
    R"({"friction":0.5,"contacts":[{"position":[1,0,0],"normal":[0,0,0]},{"position":[-1,0,0],"normal":[-1,0,0]}]} x)",
    R"({"contacts":[{"position":[1,0,0],"normal":[1,0,0]},{"position":[-1,0,0],"normal":[-1,0,0]}]})",
    R"([1,2,3])",
    R"({"friction":0.5,"contacts":[{"position":[1,0,0],"normal":[1,0,0]},{"position":[-1,0,0],"normal":[-1,0,0]}],"x":[1.,2]})",
    R"({"friction":0.5,"contacts":[{"position":[1,0,0],"normal":[1,0,0]},{"position":[-1,0,0],"normal":[-1,0,0]}],"x":tru})",
};

TEST(JsonIo, FastLineReaderAgreesWithNlohmann) {
  for (const std::string& line : kLines) expectSameOutcome(line);
}

TEST(JsonIo, FastLineReaderAgreesOnTruncationsAndMutations) {
  // Every prefix of every line, and seeded single-byte mutations with JSON-significant bytes.
  for (const std::string& line : kLines)
    for (size_t k = 0; k < line.size(); ++k) expectSameOutcome(line.substr(0, k));
  std::mt19937 rng(15);
  const std::string alphabet = "{}[]:,\" \t-+.eE0123456789tfnul\\ax\x01\x7f\xc3";
  for (int s = 0; s < 20000; ++s) {
    std::string line = kLines[rng() % 5];
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int e = 0; e < edits; ++e) line[rng() % line.size()] = alphabet[rng() % alphabet.size()];
    expectSameOutcome(line);
    if (::testing::Test::HasFailure()) break;
  }
}

TEST(JsonIo, QualityLineWriterMatchesNlohmannDump) {
  std::mt19937 rng(16);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> specials = {0.0, -0.0, 1.0, 1e-5, 1e-4, 123456789012345.0, 1e16, 1e300, 5e-324, 0.1, 2.0 / 3.0};
  for (int s = 0; s < 2000; ++s) {
    QualityResult r;
    const auto pick = [&]() {
      if (rng() % 4 == 0) return specials[rng() % specials.size()];
      return u(rng) * std::pow(10.0, static_cast<int>(rng() % 40) - 20);
    };
    r.value = pick();
    r.lower = pick();
    r.upper = pick();
    r.force_closure = rng() % 2;
    r.iterations = static_cast<int>(rng() % 100000) - 3;
    for (int k = 0; k < 6; ++k) r.weakest_direction[k] = pick();
    std::string line;
    appendQualityJson(&line, r);
    EXPECT_EQ(line, qualityToJson(r).dump());
  }
}

TEST(JsonIo, ContactModelRoundTrips) {
  Grasp g;
  g.friction = 0.4;
  g.contact_model = ContactModel::Soft;
  g.torsional_friction_m = 0.0025;
  g.contacts = {{{0.05, 0, 0}, {1, 0, 0}}, {{-0.05, 0, 0}, {-1, 0, 0}}};
  g.contacts[1].model = ContactModel::Point;
  g.contacts[0].torsional_friction_m = 0.003;
  const json j = graspToJson(g);
  EXPECT_EQ(j["contact_model"], "soft");
  EXPECT_EQ(j["torsional_friction"], 0.0025);
  const Grasp back = graspFromJsonLine(j.dump(), "rt");
  expectSameGrasp(validatedGrasp(g), back, j.dump());
  // Point-contact grasps keep the original keys only.
  Grasp p = g;
  p.contact_model = ContactModel::Point;
  for (Contact& c : p.contacts) {
    c.model.reset();
    c.torsional_friction_m.reset();
  }
  const json jp = graspToJson(p);
  EXPECT_FALSE(jp.contains("contact_model"));
  EXPECT_FALSE(jp.contains("torsional_friction"));
  EXPECT_FALSE(jp["contacts"][0].contains("contact_model"));
}

}  // namespace
}  // namespace raygrasp
