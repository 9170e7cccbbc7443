// A job description as POST /api/v1/jobs takes it: what is refused, with
// which status and code (400 bad_request: malformed or wrong types; 404
// not_found: unknown assets; 422 invalid: out of range or unknown names),
// and the defaults a short description gets.
#include "jobs/job_spec.h"

#include <gtest/gtest.h>

#include "service_data.h"
#include "service_error.h"

namespace tessera {
namespace {

using json = nlohmann::json;

class JobSpecTest : public testing::Test {
 protected:
  json minimal() const { return {{"scene", data.scene}, {"width", 64}, {"height", 48}, {"spp", 16}}; }
  json with(json fields) const {
    json body = minimal();
    body.update(fields);
    return body;
  }
  // "status code: message" of the refusal, or "accepted".
  std::string refusal(const json& body, const JobLimits& limits = JobLimits{}) const {
    try {
      JobSpec::parse(body, limits, *data.assets);
    } catch (const ServiceError& e) {
      return std::to_string(e.status()) + " " + e.code() + ": " + e.what();
    }
    return "accepted";
  }
  std::string status(const json& body, const JobLimits& limits = JobLimits{}) const {
    const std::string r = refusal(body, limits);
    return r.substr(0, r.find(':'));
  }

  ServiceData data;
};

TEST_F(JobSpecTest, AShortDescriptionGetsTheDefaults) {
  const JobSpec s = JobSpec::parse(minimal(), JobLimits{}, *data.assets);
  EXPECT_EQ(s.width, 64);
  EXPECT_EQ(s.height, 48);
  EXPECT_EQ(s.spp, 16u);
  EXPECT_EQ(s.strategy, "mis");
  EXPECT_EQ(s.misHeuristic, "balance");
  EXPECT_EQ(s.sampler, "sobol");
  EXPECT_EQ(s.seed, 0u);
  EXPECT_EQ(s.tile, 32);
  EXPECT_EQ(s.priority, 0);
  EXPECT_EQ(s.maxDepth, 256);
  EXPECT_EQ(s.rrDepth, 3);
  EXPECT_EQ(s.lightUnits, "photometric");
  EXPECT_EQ(s.lightSampler, "power");
  EXPECT_TRUE(s.misCompensation);
  EXPECT_EQ(s.triangleSampling, "auto");
  EXPECT_EQ(s.misAllocation, "even");
  EXPECT_FALSE(s.camera);
  EXPECT_TRUE(s.probe.empty());
}

TEST_F(JobSpecTest, TheStoredFormParsesBackToTheSameSpec) {
  const JobSpec s = JobSpec::parse(
      with({{"strategy", "light"}, {"seed", 7}, {"tile", 16}, {"priority", -2},
            {"camera", {{"position", {0, 1, 5}}, {"look_at", {0, 1, 0}}}}}),
      JobLimits{}, *data.assets);
  EXPECT_EQ(JobSpec::parse(s.toJson(), JobLimits{}, *data.assets).toJson(), s.toJson());
}

TEST_F(JobSpecTest, MissingRequiredFieldsAreBadRequests) {
  for (const char* name : {"scene", "width", "height", "spp"}) {
    json body = minimal();
    body.erase(name);
    EXPECT_EQ(status(body), "400 bad_request") << name;
  }
  EXPECT_EQ(status(json::array()), "400 bad_request");
}

TEST_F(JobSpecTest, WrongTypesAreBadRequests) {
  EXPECT_EQ(status(with({{"width", "64"}})), "400 bad_request");
  EXPECT_EQ(status(with({{"scene", 3}})), "400 bad_request");
  EXPECT_EQ(status(with({{"probe_rotation_deg", "a"}})), "400 bad_request");
  EXPECT_EQ(status(with({{"camera", "front"}})), "400 bad_request");
  EXPECT_EQ(status(with({{"camera", {{"position", {0, 1}}, {"look_at", {0, 0, 0}}}}})), "400 bad_request");
}

TEST_F(JobSpecTest, ValuesOutOfRangeAreInvalid) {
  EXPECT_EQ(status(with({{"width", 0}})), "422 invalid");
  EXPECT_EQ(status(with({{"width", 8193}})), "422 invalid");
  EXPECT_EQ(status(with({{"spp", 0}})), "422 invalid");
  EXPECT_EQ(status(with({{"tile", 4}})), "422 invalid");
  EXPECT_EQ(status(with({{"tile", 257}})), "422 invalid");
  EXPECT_EQ(status(with({{"width", 1.5}})), "422 invalid");
  EXPECT_EQ(status(with({{"seed", -1}})), "422 invalid");
  EXPECT_EQ(status(with({{"priority", 1000001}})), "422 invalid");
  EXPECT_EQ(status(with({{"probe_rotation_deg", 1e300}})), "422 invalid");
  EXPECT_EQ(status(with({{"mis_compensation", 1}})), "422 invalid");
  EXPECT_EQ(status(with({{"target_error", 0}})), "422 invalid");
  EXPECT_EQ(status(with({{"target_error", 1.5}})), "422 invalid");
  EXPECT_EQ(status(with({{"target_error", "1e-3"}})), "400 bad_request");
  EXPECT_EQ(status(with({{"target_error", 1e-3}, {"mis_allocation", "adaptive"}})), "422 invalid");
  // Decisions are per 8x8 block: a tile of another size would clip them.
  EXPECT_EQ(status(with({{"target_error", 1e-3}, {"tile", 20}})), "422 invalid");
  EXPECT_EQ(status(with({{"target_error", 1e-3}, {"tile", 24}})), "accepted");
  EXPECT_EQ(status(with({{"tile", 20}})), "accepted");
  EXPECT_EQ(status(with({{"time_limit_s", 0}})), "422 invalid");
  EXPECT_EQ(status(with({{"time_limit_s", 2592001}})), "422 invalid");
}

TEST_F(JobSpecTest, TheSampleLimitCountsWidthHeightAndSpp) {
  JobLimits limits;
  limits.maxSamplesTotal = 64 * 48 * 16;
  EXPECT_EQ(refusal(minimal(), limits), "accepted");
  EXPECT_EQ(status(with({{"spp", 17}}), limits), "422 invalid");
  limits.maxSpp = 8;
  EXPECT_EQ(status(minimal(), limits), "422 invalid");
}

TEST_F(JobSpecTest, UnknownNamesAndFieldsAreInvalid) {
  EXPECT_EQ(status(with({{"strategy", "pathguiding"}})), "422 invalid");
  EXPECT_EQ(status(with({{"sampler", "halton"}})), "422 invalid");
  EXPECT_EQ(status(with({{"light_units", "lumens"}})), "422 invalid");
  EXPECT_EQ(status(with({{"colour", "red"}})), "422 invalid");
  EXPECT_EQ(status(with({{"camera", {{"position", {0, 1, 5}}, {"look_at", {0, 1, 0}}, {"zoom", 2}}}})),
            "422 invalid");
}

TEST_F(JobSpecTest, UnknownAssetsAreNotFound) {
  EXPECT_EQ(status(with({{"scene", std::string(64, 'a')}})), "404 not_found");
  EXPECT_EQ(status(with({{"scene", "../etc"}})), "404 not_found");
  EXPECT_EQ(status(with({{"probe", std::string(64, 'b')}})), "404 not_found");
}

TEST_F(JobSpecTest, ProbeSettingsNeedAProbe) {
  EXPECT_EQ(status(with({{"probe_intensity", 2}})), "422 invalid");
  EXPECT_EQ(status(with({{"probe_mapping", "latlong"}})), "422 invalid");
}

TEST_F(JobSpecTest, ACameraLookingAtItselfIsInvalid) {
  EXPECT_EQ(status(with({{"camera", {{"position", {1, 2, 3}}, {"look_at", {1, 2, 3}}}}})), "422 invalid");
  EXPECT_EQ(status(with({{"camera", {{"position", {0, 0, 5}}, {"look_at", {0, 0, 0}}, {"up", {0, 0, 0}}}}})),
            "422 invalid");
  EXPECT_EQ(status(with({{"camera", {{"position", {0, 0, 5}}, {"look_at", {0, 0, 0}}, {"yfov_deg", 180}}}})),
            "422 invalid");
}

}  // namespace
}  // namespace tessera
