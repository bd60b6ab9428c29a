// ddmr/dds/security.hpp — DDS Security's files (docs/ros2.md "Security"): where they are in an
// SROS2 keystore, their validation before anything starts, and `ddmr keys`, which makes a
// keystore. On OpenSSL's libcrypto; no Cyclone DDS header (the configuration parser uses it).
// Start-up only.
#pragma once

#include <cstdint>
#include <ctime>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "ddmr/dds/settings.hpp"

namespace ddmr::dds {

// The six files of one enclave, absolute paths.
struct SecurityFiles {
    std::string identity_ca;     // <keystore>/public/identity_ca.cert.pem
    std::string permissions_ca;  // <keystore>/public/permissions_ca.cert.pem
    std::string certificate;     // <keystore>/enclaves/<enclave>/cert.pem
    std::string private_key;     // <keystore>/enclaves/<enclave>/key.pem
    std::string governance;      // <keystore>/enclaves/<enclave>/governance.p7s
    std::string permissions;     // <keystore>/enclaves/<enclave>/permissions.p7s
};

// "" or what is wrong with the enclave path ("/ddmr/firmware": '/'-separated names of letters,
// digits and '_', starting with '/').
std::string enclave_problem(const std::string& enclave);

// The files of s (keystore made absolute against the working directory).
SecurityFiles security_files(const SecuritySettings& s);

// Each returns "" or "<file>: <reason>" (the reason as a reader can act on it). `now` is the
// time the validity periods are checked at.
//   readable: the file exists, is a regular file and can be read
std::string check_readable(const std::string& file);
//   the certificate (PEM) chains to the CA (PEM, self-signed) and both are valid at `now`
std::string check_certificate(const std::string& ca_file, const std::string& cert_file, std::time_t now);
//   the private key (PEM, unencrypted) is the certificate's
std::string check_private_key(const std::string& cert_file, const std::string& key_file);
//   the S/MIME document's signature verifies against the CA, the signer's certificate valid at `now`
std::string check_signed_document(const std::string& ca_file, const std::string& p7s_file, std::time_t now);

//   the same, and the signed content (the XML) into content_out
std::string signed_document_content(const std::string& ca_file, const std::string& p7s_file, std::time_t now,
                                    std::string& content_out);
// Whether a governance or permissions document's <domains> name the domain (<id>, <id_range>).
bool names_domain(const std::string& xml, std::uint32_t domain);

// All of the above on the files of s, in that order, then (domain_id given) that the governance
// and the permissions name the domain; the first problem ("" = none).
// command_topics given (the DDS names, rt/...: command_topics(settings)), the governance must also
// protect them (governance_problem): a signed but permissive governance is refused, not "security on".
std::string check_security(const SecuritySettings& s, std::time_t now,
                           std::optional<std::uint32_t> domain_id = std::nullopt,
                           const std::vector<std::string>& command_topics = {});

// The DDS topic names the robot takes commands on: rt/[<ns>/]cmd_vel, path, command.
std::vector<std::string> command_topics(const Settings& s);

// What a verified governance document leaves open for `domain` ("" = nothing): its first
// <domain_rule> naming the domain must refuse unauthenticated participants and control joining,
// and for each command topic the first <topic_rule> whose <topic_expression> matches it (fnmatch,
// as the access control plugin matches) must control writing and encrypt the data. docs/ros2.md
// "Security": this is what lets a keystore take the place of dds.allow_insecure_network.
std::string governance_problem(const std::string& xml, std::uint32_t domain,
                               const std::vector<std::string>& command_topics);

// ---- `ddmr keys` ----

class KeysError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// One enclave of the keystore and the topics its permissions allow (DDS names, "rt/...").
struct EnclaveGrant {
    std::string enclave;  // "/ddmr/planner"
    std::vector<std::string> publish;
    std::vector<std::string> subscribe;
};

struct KeystoreSpec {
    std::string dir;  // must not exist yet
    std::uint32_t domain_id = 0;
    std::time_t not_before = 0;  // certificates and permissions valid from ...
    std::time_t not_after = 0;   // ... to
    std::vector<EnclaveGrant> enclaves;
    // The governance: authentication required (no unauthenticated participant), access control
    // on join and on every topic, these topics' data and metadata encrypted (the rest signed).
    std::vector<std::string> protected_topics;
    std::string ca_name = "ddmr";  // the CAs' common names: "<ca_name> identity CA", "... permissions CA"
};

// The keystore ddmr uses (docs/ros2.md "Security"): enclaves /ddmr/firmware, /ddmr/operator,
// /ddmr/planner, /ddmr/viewer with the topics of `s` (namespace, topic names), valid `days` from
// `now`.
KeystoreSpec default_keystore(const std::string& dir, const Settings& s, std::time_t now, double days);

// Writes the keystore (SROS2's layout; CA keys under private/, mode 0600) into a new folder next
// to spec.dir and renames it to spec.dir: all of it or nothing. Throws KeysError (spec.dir
// exists, a file cannot be written, OpenSSL fails).
void create_keystore(const KeystoreSpec& spec);

// The documents themselves (unsigned XML), for the tests and docs/ros2.md.
std::string governance_xml(const KeystoreSpec& spec);
std::string permissions_xml(const KeystoreSpec& spec, const EnclaveGrant& g);

}  // namespace ddmr::dds
