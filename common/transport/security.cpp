#include "common/transport/security.hpp"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>

namespace omnislam::transport {

namespace {

namespace fs = std::filesystem;

template <class T, void (*F)(T*)>
struct Deleter {
  void operator()(T* p) const { F(p); }
};
using BioPtr = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using X509Ptr = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using KeyPtr = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Pkcs7Ptr = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;
using StorePtr = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;

/// OpenSSL's last error as text ("" when none), clearing the queue.
std::string ssl_error() {
  std::string out;
  while (const unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    if (!out.empty()) out += "; ";
    out += buf;
  }
  return out;
}

std::string asn1_time_text(const ASN1_TIME* t) {
  BioPtr b(BIO_new(BIO_s_mem()));
  ASN1_TIME_print(b.get(), t);
  char* data = nullptr;
  const long n = BIO_get_mem_data(b.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

Status readable(const std::string& path, const std::string& what, const std::string& hint) {
  std::error_code ec;
  if (!fs::exists(path, ec))
    return fail("security: " + path + ": no such file (" + what + ")" + hint);
  if (std::ifstream f(path); !f) return fail("security: " + path + ": not readable (" + what + ")");
  return {};
}

Result<X509Ptr> read_certificate(const std::string& path, const std::string& what) {
  BioPtr b(BIO_new_file(path.c_str(), "r"));
  if (!b) return fail("security: " + path + ": cannot open (" + what + ")");
  X509Ptr c(PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr));
  if (!c) return fail("security: " + path + ": not a PEM certificate (" + what + "): " + ssl_error());
  return c;
}

/// In its validity period now?
Status within_validity(X509* c, const std::string& path, const std::string& what) {
  if (X509_cmp_current_time(X509_get0_notBefore(c)) > 0)
    return fail("security: " + path + ": " + what + " is not valid before " +
                asn1_time_text(X509_get0_notBefore(c)));
  if (X509_cmp_current_time(X509_get0_notAfter(c)) < 0)
    return fail("security: " + path + ": " + what + " expired on " + asn1_time_text(X509_get0_notAfter(c)));
  return {};
}

std::string subject_rfc2253(X509* c) {
  BioPtr b(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(b.get(), X509_get_subject_name(c), 0, XN_FLAG_RFC2253);
  char* data = nullptr;
  const long n = BIO_get_mem_data(b.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

/// Verifies an S/MIME (clear-signed) document against `ca`; returns the signed text.
Result<std::string> verified_document(const std::string& path, X509* ca, const std::string& ca_path,
                                      const std::string& what) {
  BioPtr in(BIO_new_file(path.c_str(), "r"));
  if (!in) return fail("security: " + path + ": cannot open (" + what + ")");
  BIO* content = nullptr;
  Pkcs7Ptr p7(SMIME_read_PKCS7(in.get(), &content));
  BioPtr content_owner(content);
  if (!p7)
    return fail("security: " + path + ": not an S/MIME signed document (" + what + "): " + ssl_error());
  StorePtr store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);
  BioPtr out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content, out.get(), PKCS7_TEXT) != 1)
    return fail("security: " + path + ": the signature does not verify against the permissions CA " + ca_path +
                " (" + what + " tampered with, or signed by another CA): " + ssl_error());
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

/// "2027-12-18T04:41:43" (UTC; DDS Security's xs:dateTime without zone) -> time_t.
bool parse_xsd_time(const std::string& s, std::time_t& out) {
  std::tm tm{};
  if (!strptime(s.c_str(), "%Y-%m-%dT%H:%M:%S", &tm)) return false;
  out = timegm(&tm);
  return true;
}

}  // namespace

std::string file_uri(const std::string& path) { return "file://" + path; }

Result<SecurityFiles> load_security_files(const std::string& dir, const std::string& identity) {
  std::error_code ec;
  if (dir.empty()) return fail("security: no security folder given");
  if (!fs::is_directory(dir, ec))
    return fail("security: " + dir + ": the security folder does not exist (make it with tools/security-init --out " +
                dir + ")");
  if (identity.empty()) return fail("security: empty identity name");
  const fs::path root = fs::absolute(dir, ec).lexically_normal();
  SecurityFiles f;
  f.identity = identity;
  f.identity_ca = (root / "ca.pem").string();
  f.permissions_ca = fs::exists(root / "permissions_ca.pem") ? (root / "permissions_ca.pem").string() : f.identity_ca;
  f.governance = (root / "governance.p7s").string();
  f.identity_certificate = (root / identity / "cert.pem").string();
  f.private_key = (root / identity / "key.pem").string();
  f.permissions = (root / identity / "permissions.p7s").string();

  const std::string issue = "; issue it with tools/security-init --out " + root.string() + " --no-services --client " +
                            identity;
  for (const auto& [path, what, hint] :
       {std::tuple{f.identity_ca, std::string("identity CA"), std::string()},
        std::tuple{f.governance, std::string("governance"), std::string()},
        std::tuple{f.identity_certificate, "identity certificate of '" + identity + "'", issue},
        std::tuple{f.private_key, "private key of '" + identity + "'", issue},
        std::tuple{f.permissions, "permissions of '" + identity + "'", issue}}) {
    if (auto s = readable(path, what, hint); !s) return s.error();
  }

  auto ca = read_certificate(f.identity_ca, "identity CA");
  if (!ca) return ca.error();
  if (auto s = within_validity(ca->get(), f.identity_ca, "the identity CA"); !s) return s.error();
  auto cert = read_certificate(f.identity_certificate, "identity certificate of '" + identity + "'");
  if (!cert) return cert.error();
  if (X509_verify(cert->get(), X509_get0_pubkey(ca->get())) != 1)
    return fail("security: " + f.identity_certificate + ": not signed by the identity CA " + f.identity_ca +
                " (tampered with, or issued by another CA)");
  if (auto s = within_validity(cert->get(), f.identity_certificate, "the certificate of '" + identity + "'"); !s)
    return s.error();
  {
    BioPtr b(BIO_new_file(f.private_key.c_str(), "r"));
    KeyPtr key(b ? PEM_read_bio_PrivateKey(b.get(), nullptr, nullptr, nullptr) : nullptr);
    if (!key) return fail("security: " + f.private_key + ": not a PEM private key: " + ssl_error());
    if (X509_check_private_key(cert->get(), key.get()) != 1) {
      ssl_error();
      return fail("security: " + f.private_key + ": does not belong to the certificate " + f.identity_certificate);
    }
  }

  X509Ptr perm_ca_owner;
  X509* perm_ca = ca->get();
  if (f.permissions_ca != f.identity_ca) {
    auto pca = read_certificate(f.permissions_ca, "permissions CA");
    if (!pca) return pca.error();
    perm_ca_owner = std::move(*pca);
    perm_ca = perm_ca_owner.get();
  }
  auto gov = verified_document(f.governance, perm_ca, f.permissions_ca, "governance");
  if (!gov) return gov.error();
  if (gov->find("<domain_access_rules>") == std::string::npos)
    return fail("security: " + f.governance + ": signed, but not a governance document (no <domain_access_rules>)");
  auto perm = verified_document(f.permissions, perm_ca, f.permissions_ca, "permissions of '" + identity + "'");
  if (!perm) return perm.error();

  // The grant must be for this certificate's subject and valid now.
  const std::string subject = subject_rfc2253(cert->get());
  std::smatch m;
  if (!std::regex_search(*perm, m, std::regex("<subject_name>\\s*([^<]*?)\\s*</subject_name>")))
    return fail("security: " + f.permissions + ": no <subject_name> in the permissions");
  if (m[1].str() != subject)
    return fail("security: " + f.permissions + ": the grant is for '" + m[1].str() + "', the certificate " +
                f.identity_certificate + " is '" + subject + "'");
  const std::time_t now = std::time(nullptr);
  std::smatch nb, na;
  std::time_t t_nb = 0, t_na = 0;
  if (!std::regex_search(*perm, nb, std::regex("<not_before>\\s*([^<]*?)\\s*</not_before>")) ||
      !std::regex_search(*perm, na, std::regex("<not_after>\\s*([^<]*?)\\s*</not_after>")) ||
      !parse_xsd_time(nb[1].str(), t_nb) || !parse_xsd_time(na[1].str(), t_na))
    return fail("security: " + f.permissions + ": no readable <validity> (<not_before>, <not_after>)");
  if (now < t_nb) return fail("security: " + f.permissions + ": the grant is not valid before " + nb[1].str());
  if (now > t_na) return fail("security: " + f.permissions + ": the grant expired on " + na[1].str() + " UTC");
  return f;
}

}  // namespace omnislam::transport
