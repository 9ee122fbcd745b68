// SiteKnowledge reads what a user knows of a site: the surveyed values, never the survey truth.
#include "bench/site_knowledge.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/site_generator.h"

namespace icewatch::bench {
namespace {

TEST(SiteKnowledgeTest, ReadsTheSurveyNotTheTruth) {
  const sim::Scenario s = sim::ParseScenario(sim::GenerateSite(9).dump(), "generated-9");
  ASSERT_FALSE(s.waterline.empty());
  const SiteKnowledge k = SiteKnowledgeFromScenario(s);

  ASSERT_EQ(k.shoreline.size(), s.reservoir.size());
  double off_truth = 0.0;
  for (std::size_t i = 0; i < s.reservoir.size(); ++i) {
    EXPECT_EQ(k.shoreline[i], s.reservoir[i]);
    off_truth = std::max(off_truth, (k.shoreline[i] - s.waterline[i]).norm());
  }
  EXPECT_GT(off_truth, 0.2);  // the test can tell the two apart
  EXPECT_NEAR(k.reservoir_area_m2, *s.reservoir_area_m2, 0.1);

  ASSERT_EQ(k.gcps.size(), s.gcps.size());
  for (std::size_t i = 0; i < s.gcps.size(); ++i) {
    EXPECT_EQ(k.gcps[i].enu, s.gcps[i].enu);
    EXPECT_NE(k.gcps[i].enu, s.gcps[i].truth_enu);
  }

  ASSERT_EQ(k.cameras.size(), 2u);
  for (std::size_t c = 0; c < 2; ++c) {
    ASSERT_NE(s.cameras[c].truth.k1_offset, 0.0);
    ASSERT_EQ(k.cameras[c].lens.k1.size(), s.cameras[c].lens.k1.size());
    for (std::size_t i = 0; i < s.cameras[c].lens.k1.size(); ++i) {
      EXPECT_EQ(k.cameras[c].lens.k1[i].second, s.cameras[c].lens.k1[i].second);  // datasheet
    }
  }

  // The gauge, not the true level, per epoch.
  ASSERT_EQ(k.gauge_up_m.size(), s.ice.size());
  EXPECT_EQ(k.surface_up_m, s.surface_up_m);
  for (std::size_t e = 0; e < s.ice.size(); ++e) {
    ASSERT_TRUE(s.ice[e].gauge_up_m.has_value());
    EXPECT_EQ(k.gauge_up_m[e], *s.ice[e].gauge_up_m);
  }
}

TEST(SiteKnowledgeTest, WithoutAGaugeTheFixedLevel) {
  sim::SiteGeneratorOptions o;
  o.survey_imperfections = false;
  const sim::Scenario s = sim::ParseScenario(sim::GenerateSite(9, o).dump(), "generated-9");
  const SiteKnowledge k = SiteKnowledgeFromScenario(s);
  ASSERT_EQ(k.gauge_up_m.size(), s.ice.size());
  for (double g : k.gauge_up_m) EXPECT_EQ(g, s.surface_up_m);
}

}  // namespace
}  // namespace icewatch::bench
