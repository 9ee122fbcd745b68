#include "drivers/onvif/wsse.h"

#include <gtest/gtest.h>

#include "drivers/onvif/onvif_parse.h"

namespace icewatch::drivers::onvif {
namespace {

std::string Nonce() {
  std::string n;
  for (int i = 0; i < 16; ++i) n.push_back(static_cast<char>(i));
  return n;
}

// Reference value computed independently (Python hashlib/base64) for
// nonce = bytes 0..15, created = 2026-12-13T18:22:07.000Z, password = s3cret.
TEST(Wsse, PasswordDigestMatchesAnIndependentComputation) {
  EXPECT_EQ(PasswordDigest(Nonce(), "2026-12-13T18:22:07.000Z", "s3cret"),
            "SMTsxLilV0VE0KCsv1aKcm/fI6M=");
  EXPECT_EQ(Base64Encode(Nonce()), "AAECAwQFBgcICQoLDA0ODw==");
  EXPECT_NE(PasswordDigest(Nonce(), "2026-12-13T18:22:08.000Z", "s3cret"),
            "SMTsxLilV0VE0KCsv1aKcm/fI6M=");
}

TEST(Wsse, HeaderUsesOneCreatedForTimestampAndToken) {
  const auto created = *ParseIsoUtc("2026-12-13T18:22:07Z");
  const std::string header = BuildSecurityHeader({"admin", "s3cret", false, Nonce(), created});
  const std::string c = "<wsu:Created>2026-12-13T18:22:07.000Z</wsu:Created>";
  const auto first = header.find(c);
  ASSERT_NE(first, std::string::npos);
  EXPECT_NE(header.find(c, first + 1), std::string::npos);
  EXPECT_NE(header.find("#PasswordDigest\">SMTsxLilV0VE0KCsv1aKcm/fI6M=</wsse:Password>"),
            std::string::npos);
  EXPECT_NE(header.find("AAECAwQFBgcICQoLDA0ODw=="), std::string::npos);
  EXPECT_EQ(header.find("s3cret"), std::string::npos);  // never the clear password
}

TEST(Wsse, PasswordTextOnlyWhenAsked) {
  const std::string header =
      BuildSecurityHeader({"admin", "a<b", true, Nonce(), Clock::from_time_t(0)});
  EXPECT_NE(header.find("#PasswordText\">a&lt;b</wsse:Password>"), std::string::npos);
}

TEST(Wsse, FormatsUtcWithMilliseconds) {
  EXPECT_EQ(FormatIsoUtc(Clock::from_time_t(0) + std::chrono::milliseconds(1500)),
            "1970-01-01T00:00:01.500Z");
  EXPECT_EQ(RandomNonce().size(), 16u);
  EXPECT_NE(RandomNonce(), RandomNonce());
}

}  // namespace
}  // namespace icewatch::drivers::onvif
