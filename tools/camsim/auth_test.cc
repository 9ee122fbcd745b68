// HTTP digest (RFC 2617/7616) and WS-Security UsernameToken checks.
#include <gtest/gtest.h>

#include <chrono>
#include <pugixml.hpp>

#include "tools/camsim/crypto_util.h"
#include "tools/camsim/http_digest.h"
#include "tools/camsim/wsse.h"

namespace icewatch::camsim {
namespace {

TEST(HttpDigest, AnswerMatchesRfc2617Example) {
  // RFC 2617 section 3.5.
  const std::string challenge =
      "Digest realm=\"testrealm@host.com\", qop=\"auth,auth-int\", "
      "nonce=\"dcd98b7102dd2f0e8b11d0f600bfb0c093\", opaque=\"5ccc069c403ebaf9f0171e9517f40e41\"";
  const std::string answer = DigestAuth::Answer(challenge, "Mufasa", "Circle Of Life", "GET",
                                                "/dir/index.html", "0a4f113b", 1);
  EXPECT_EQ(ParseDigestParams(answer)["response"], "6629fae49393a05397450978507c4ef1");
  EXPECT_EQ(ParseDigestParams(answer)["nc"], "00000001");
}

TEST(HttpDigest, ParsesQuotedAndBareParameters) {
  auto p = ParseDigestParams(R"(Digest realm="a, b", qop=auth, NC=00000002, uri="/x?y=1")");
  EXPECT_EQ(p["realm"], "a, b");
  EXPECT_EQ(p["qop"], "auth");
  EXPECT_EQ(p["nc"], "00000002");
  EXPECT_EQ(p["uri"], "/x?y=1");
  EXPECT_TRUE(ParseDigestParams("Basic YWRtaW46eA==").empty());
}

TEST(HttpDigest, ChallengeAnswerCheckRoundTrip) {
  const DigestAuth auth("camsim", "admin", "secret");
  const std::string challenge = auth.Challenge();
  EXPECT_NE(challenge.find("qop=\"auth\""), std::string::npos);
  const std::string good =
      DigestAuth::Answer(challenge, "admin", "secret", "GET", "/snapshot.jpg", "abc", 1);
  EXPECT_EQ(auth.Check(good, "GET", "/snapshot.jpg"), DigestAuth::Result::kOk);
  EXPECT_EQ(auth.Check(good, "PUT", "/snapshot.jpg"), DigestAuth::Result::kBad);
  EXPECT_EQ(auth.Check(good, "GET", "/other"), DigestAuth::Result::kBad);
  const std::string wrong =
      DigestAuth::Answer(challenge, "admin", "nope", "GET", "/snapshot.jpg", "abc", 1);
  EXPECT_EQ(auth.Check(wrong, "GET", "/snapshot.jpg"), DigestAuth::Result::kBad);
  // A nonce this server did not issue.
  const DigestAuth other("camsim", "admin", "secret");
  const std::string foreign =
      DigestAuth::Answer(other.Challenge(), "admin", "secret", "GET", "/snapshot.jpg", "a", 1);
  EXPECT_EQ(auth.Check(foreign, "GET", "/snapshot.jpg"), DigestAuth::Result::kBad);
  EXPECT_EQ(auth.Check("", "GET", "/"), DigestAuth::Result::kMissing);
}

TEST(HttpDigest, OldNonceIsStale) {
  const DigestAuth auth("camsim", "admin", "secret", /*nonce_lifetime_s=*/-1.0);
  const std::string answer =
      DigestAuth::Answer(auth.Challenge(), "admin", "secret", "GET", "/", "c", 1);
  EXPECT_EQ(auth.Check(answer, "GET", "/"), DigestAuth::Result::kStale);
}

TEST(Wsse, PasswordDigestMatchesKnownVector) {
  // Base64(SHA1(nonce + created + password)), vector computed independently (Python hashlib).
  std::string nonce;
  ASSERT_TRUE(Base64Decode("LKqI6G/AikKCQrN0zqZFlg==", &nonce));
  EXPECT_EQ(PasswordDigest(nonce, "2010-09-16T07:50:45Z", "userpassword"),
            "tuOSpGlFlIXsozq4HFNeeGeFLEI=");
}

UsernameToken Token(const std::string& password, std::chrono::system_clock::time_point created) {
  const std::string nonce = RandomBytes(16);
  UsernameToken t;
  t.username = "admin";
  t.created = FormatXsDateTime(created);
  t.nonce_b64 = Base64Encode(nonce);
  t.password = PasswordDigest(nonce, t.created, password);
  return t;
}

TEST(Wsse, ChecksPasswordAndCreatedAgainstTheDeviceClock) {
  const auto now = std::chrono::system_clock::now();
  using std::chrono::seconds;
  EXPECT_EQ(CheckUsernameToken(Token("pw", now), "admin", "pw", now, 5), WsseResult::kOk);
  EXPECT_EQ(CheckUsernameToken(Token("bad", now), "admin", "pw", now, 5), WsseResult::kBadPassword);
  EXPECT_EQ(CheckUsernameToken(Token("pw", now - seconds(6)), "admin", "pw", now, 5),
            WsseResult::kStale);
  EXPECT_EQ(CheckUsernameToken(Token("pw", now + seconds(6)), "admin", "pw", now, 5),
            WsseResult::kStale);
  // A skewed device clock: the same token is stale against it.
  EXPECT_EQ(CheckUsernameToken(Token("pw", now), "admin", "pw", now + seconds(3600), 5),
            WsseResult::kStale);
  UsernameToken bad = Token("pw", now);
  bad.nonce_b64 = "***";
  EXPECT_EQ(CheckUsernameToken(bad, "admin", "pw", now, 5), WsseResult::kMalformed);
  const UsernameToken text{"admin", "pw", /*password_digest=*/false, "", ""};
  EXPECT_EQ(CheckUsernameToken(text, "admin", "pw", now, 5), WsseResult::kBadPassword);
  EXPECT_EQ(CheckUsernameToken(text, "admin", "pw", now, 5, true), WsseResult::kOk);
}

TEST(Wsse, FindsTheTokenByLocalNames) {
  pugi::xml_document doc;
  ASSERT_TRUE(doc.load_string(
      "<h xmlns:a='x'><a:Security><a:UsernameToken><a:Username>u</a:Username>"
      "<a:Password Type='...#PasswordDigest'>d</a:Password><a:Nonce>bm9uY2U=</a:Nonce>"
      "<b:Created xmlns:b='y'>2026-01-01T00:00:00Z</b:Created></a:UsernameToken></a:Security>"
      "</h>"));
  const auto t = FindUsernameToken(doc.document_element());
  ASSERT_TRUE(t);
  EXPECT_EQ(t->username, "u");
  EXPECT_TRUE(t->password_digest);
  EXPECT_EQ(t->created, "2026-01-01T00:00:00Z");
  EXPECT_FALSE(FindUsernameToken(doc.document_element().first_child().first_child()));
}

TEST(Wsse, ParsesXsDateTimeWithZones) {
  const auto z = ParseXsDateTime("2026-12-05T10:00:00Z");
  const auto off = ParseXsDateTime("2026-12-05T12:00:00.500+02:00");
  ASSERT_TRUE(z && off);
  EXPECT_NEAR(std::chrono::duration<double>(*off - *z).count(), 0.5, 1e-6);
  EXPECT_EQ(FormatXsDateTime(*z), "2026-12-05T10:00:00.000Z");
  EXPECT_FALSE(ParseXsDateTime("yesterday"));
  EXPECT_FALSE(ParseXsDateTime("2026-13-05T10:00:00Z"));
  EXPECT_FALSE(ParseXsDateTime("2026-12-05T10:00:00+2"));
}

}  // namespace
}  // namespace icewatch::camsim
