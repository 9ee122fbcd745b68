#include "tests/camsim_http.h"

#include <curl/curl.h>

#include <cctype>

#include "tools/camsim/crypto_util.h"
#include "tools/camsim/wsse.h"

namespace icewatch::testing {
namespace {

size_t Collect(char* data, size_t size, size_t n, void* user) {
  static_cast<std::string*>(user)->append(data, size * n);
  return size * n;
}

size_t CollectHeader(char* data, size_t size, size_t n, void* user) {
  std::string line(data, size * n);
  std::string lower = line.substr(0, 17);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower == "www-authenticate:") *static_cast<std::string*>(user) = line.substr(17);
  return size * n;
}

}  // namespace

HttpResult HttpRequest(const std::string& method, const std::string& url, const std::string& body,
                       const HttpOptions& options) {
  HttpResult r;
  CURL* curl = curl_easy_init();
  curl_easy_setopt(curl, CURLOPT_URL, url.c_str());
  curl_easy_setopt(curl, CURLOPT_CUSTOMREQUEST, method.c_str());
  curl_easy_setopt(curl, CURLOPT_NOSIGNAL, 1L);
  curl_easy_setopt(curl, CURLOPT_TIMEOUT_MS, static_cast<long>(options.timeout_s * 1000));
  curl_easy_setopt(curl, CURLOPT_CONNECTTIMEOUT_MS, 3000L);
  curl_easy_setopt(curl, CURLOPT_WRITEFUNCTION, Collect);
  curl_easy_setopt(curl, CURLOPT_WRITEDATA, &r.body);
  curl_easy_setopt(curl, CURLOPT_HEADERFUNCTION, CollectHeader);
  curl_easy_setopt(curl, CURLOPT_HEADERDATA, &r.www_authenticate);
  curl_slist* headers = nullptr;
  if (!body.empty() || method == "POST" || method == "PUT") {
    curl_easy_setopt(curl, CURLOPT_POSTFIELDS, body.c_str());
    curl_easy_setopt(curl, CURLOPT_POSTFIELDSIZE, static_cast<long>(body.size()));
    headers = curl_slist_append(
        headers, body.rfind("<?xml", 0) == 0 || body.find("Envelope") != std::string::npos
                     ? "Content-Type: application/soap+xml; charset=utf-8"
                     : "Content-Type: application/json");
    curl_easy_setopt(curl, CURLOPT_HTTPHEADER, headers);
  }
  const std::string userpwd = options.user + ":" + options.password;
  if (!options.user.empty()) {
    curl_easy_setopt(curl, CURLOPT_HTTPAUTH, CURLAUTH_DIGEST);
    curl_easy_setopt(curl, CURLOPT_USERPWD, userpwd.c_str());
  }
  const auto t0 = std::chrono::steady_clock::now();
  r.curl_code = curl_easy_perform(curl);
  r.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  curl_easy_getinfo(curl, CURLINFO_RESPONSE_CODE, &r.status);
  curl_slist_free_all(headers);
  curl_easy_cleanup(curl);
  return r;
}

std::string SoapRequestXml(const std::string& operation_xml, const std::string& user,
                           const std::string& password, double created_offset_s) {
  std::string header;
  if (!user.empty()) {
    const std::string nonce = camsim::RandomBytes(16);
    const std::string created =
        camsim::FormatXsDateTime(std::chrono::system_clock::now() +
                                 std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                     std::chrono::duration<double>(created_offset_s)));
    header =
        "<s:Header><wsse:Security xmlns:wsse=\"http://docs.oasis-open.org/wss/2004/01/"
        "oasis-200401-wss-wssecurity-secext-1.0.xsd\" xmlns:wsu=\"http://docs.oasis-open.org/"
        "wss/2004/01/oasis-200401-wss-wssecurity-utility-1.0.xsd\"><wsse:UsernameToken>"
        "<wsse:Username>" +
        user +
        "</wsse:Username><wsse:Password Type=\"http://docs.oasis-open.org/wss/2004/01/"
        "oasis-200401-wss-username-token-profile-1.0#PasswordDigest\">" +
        camsim::PasswordDigest(nonce, created, password) + "</wsse:Password><wsse:Nonce>" +
        camsim::Base64Encode(nonce) + "</wsse:Nonce><wsu:Created>" + created +
        "</wsu:Created></wsse:UsernameToken></wsse:Security></s:Header>";
  }
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?><s:Envelope "
         "xmlns:s=\"http://www.w3.org/2003/05/soap-envelope\">" +
         header + "<s:Body>" + operation_xml + "</s:Body></s:Envelope>";
}

std::string PostSoap(const std::string& url, const std::string& operation_xml,
                     const std::string& user, const std::string& password, long* status,
                     double timeout_s) {
  HttpOptions o;
  o.timeout_s = timeout_s;
  const HttpResult r = HttpRequest("POST", url, SoapRequestXml(operation_xml, user, password), o);
  if (status) *status = r.curl_code == 0 ? r.status : -r.curl_code;
  return r.body;
}

}  // namespace icewatch::testing
