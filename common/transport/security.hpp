// DDS Security (OMG DDS Security 1.1 built-in plug-ins: PKI-DH authentication,
// AES-GCM-GMAC crypto, permissions access control) for one participant.
//
// A security folder (made by tools/security-init, docs/security.md) holds
//   ca.pem                       identity CA (and permissions CA, unless
//   permissions_ca.pem           ... this file is there)
//   governance.p7s               the domain's governance, S/MIME-signed
//   <identity>/cert.pem          the participant's identity certificate
//   <identity>/key.pem           its private key
//   <identity>/permissions.p7s   what it may publish / subscribe, S/MIME-signed
// where <identity> is TransportConfig::security_identity, else the
// participant name (the service name: tracker0, pose_optimiser, ...).
//
// Before a secured participant is created every file is checked here, so a
// missing or bad file stops the participant with a message naming it (the
// vendors' own messages are terse and vendor-specific), and a secured
// configuration never falls back to an unsecured participant. The vendors
// check the same again, and check every remote participant.
#pragma once

#include <string>

#include "common/core/result.hpp"

namespace omnislam::transport {

struct SecurityFiles {
  std::string identity;              ///< the identity (sub-folder) name
  std::string identity_ca;           ///< PEM certificate
  std::string identity_certificate;  ///< PEM certificate, issued by identity_ca
  std::string private_key;           ///< PEM private key of identity_certificate
  std::string permissions_ca;        ///< PEM certificate that signed the documents
  std::string governance;            ///< S/MIME-signed governance XML
  std::string permissions;           ///< S/MIME-signed permissions XML
};

/// The files of `identity` in `dir` (absolute paths), each checked: present
/// and readable; the certificates parse and are within their validity
/// period; the identity certificate is signed by the identity CA; the key
/// belongs to the certificate; both documents carry a valid S/MIME signature
/// of the permissions CA; the permissions' grant names the certificate's
/// subject and is within its validity. The error names the file and the problem.
Result<SecurityFiles> load_security_files(const std::string& dir, const std::string& identity);

/// "file://" URI of an absolute path, as both vendors' security properties take it.
std::string file_uri(const std::string& path);

}  // namespace omnislam::transport
