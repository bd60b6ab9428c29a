// DDS Security's files: validation and `ddmr keys` (ddmr/dds/security.hpp, docs/ros2.md
// "Security"), on OpenSSL's libcrypto.
#include "ddmr/dds/security.hpp"

#include "ddmr/dds/network.hpp"

#include <fcntl.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fnmatch.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <regex>
#include <sstream>

namespace ddmr::dds {

namespace fs = std::filesystem;

namespace {

// Owned OpenSSL objects.
struct BioFree {
    void operator()(BIO* b) const { BIO_free_all(b); }
};
struct X509Free {
    void operator()(X509* x) const { X509_free(x); }
};
struct KeyFree {
    void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
struct StoreFree {
    void operator()(X509_STORE* s) const { X509_STORE_free(s); }
};
struct CtxFree {
    void operator()(X509_STORE_CTX* c) const { X509_STORE_CTX_free(c); }
};
struct P7Free {
    void operator()(PKCS7* p) const { PKCS7_free(p); }
};
using Bio = std::unique_ptr<BIO, BioFree>;
using Cert = std::unique_ptr<X509, X509Free>;
using Key = std::unique_ptr<EVP_PKEY, KeyFree>;
using Store = std::unique_ptr<X509_STORE, StoreFree>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, CtxFree>;
using P7 = std::unique_ptr<PKCS7, P7Free>;

// OpenSSL's error queue as one line (emptied).
std::string openssl_errors() {
    std::string out;
    while (const unsigned long e = ERR_get_error()) {
        char buf[256];
        ERR_error_string_n(e, buf, sizeof buf);
        const char* r = ERR_reason_error_string(e);
        if (!out.empty()) out += "; ";
        out += r ? r : buf;
    }
    return out.empty() ? "unknown OpenSSL error" : out;
}

Cert read_cert(const std::string& file, std::string& why) {
    ERR_clear_error();
    if (why = check_readable(file); !why.empty()) return nullptr;
    Bio b(BIO_new_file(file.c_str(), "r"));
    Cert c(b ? PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr) : nullptr);
    if (!c) why = file + ": not a PEM certificate (" + openssl_errors() + ")";
    return c;
}

Key read_key(const std::string& file, std::string& why) {
    ERR_clear_error();
    if (why = check_readable(file); !why.empty()) return nullptr;
    Bio b(BIO_new_file(file.c_str(), "r"));
    // No passphrase callback: an encrypted key is refused (DDS reads it without one).
    Key k(b ? PEM_read_bio_PrivateKey(
                  b.get(), nullptr, [](char*, int, int, void*) { return 0; }, nullptr)
            : nullptr);
    if (!k) why = file + ": not an unencrypted PEM private key (" + openssl_errors() + ")";
    return k;
}

// A store trusting the one CA of ca_file, the time of the checks `now`.
Store ca_store(const std::string& ca_file, std::time_t now, std::string& why) {
    Cert ca = read_cert(ca_file, why);
    if (!ca) return nullptr;
    if (X509_check_issued(ca.get(), ca.get()) != X509_V_OK) {
        why = ca_file + ": not a self-signed CA certificate";
        return nullptr;
    }
    Store st(X509_STORE_new());
    X509_STORE_add_cert(st.get(), ca.get());
    X509_VERIFY_PARAM* p = X509_STORE_get0_param(st.get());
    X509_VERIFY_PARAM_set_time(p, now);
    return st;
}

std::string utc_iso(std::time_t t) {
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
    return buf;
}

}  // namespace

std::string enclave_problem(const std::string& e) {
    if (e.empty()) return "must name the enclave (e.g. /ddmr/firmware)";
    if (e.front() != '/') return "must start with '/' (an SROS2 enclave path, e.g. /ddmr/firmware)";
    if (e.size() > 255) return "longer than 255 characters";
    bool prev_slash = true;
    for (std::size_t i = 1; i < e.size(); ++i) {
        const char c = e[i];
        if (c == '/') {
            if (prev_slash) return "has an empty name between '/'";
            prev_slash = true;
        } else if (std::isalnum(static_cast<unsigned char>(c)) || c == '_') {
            prev_slash = false;
        } else {
            return std::string("may hold only letters, digits, '_' and '/' (not '") + c + "')";
        }
    }
    if (prev_slash) return "must not end with '/'";
    return {};
}

SecurityFiles security_files(const SecuritySettings& s) {
    const fs::path ks = fs::absolute(fs::path(s.keystore)).lexically_normal();
    const fs::path en = ks / "enclaves" / s.enclave.substr(s.enclave.empty() ? 0 : 1);
    SecurityFiles f;
    f.identity_ca = (ks / "public" / "identity_ca.cert.pem").string();
    f.permissions_ca = (ks / "public" / "permissions_ca.cert.pem").string();
    f.certificate = (en / "cert.pem").string();
    f.private_key = (en / "key.pem").string();
    f.governance = (en / "governance.p7s").string();
    f.permissions = (en / "permissions.p7s").string();
    return f;
}

std::string check_readable(const std::string& file) {
    struct stat st {};
    if (::stat(file.c_str(), &st) != 0) return file + ": " + std::strerror(errno);
    if (!S_ISREG(st.st_mode)) return file + ": not a regular file";
    if (::access(file.c_str(), R_OK) != 0) return file + ": cannot be read (" + std::strerror(errno) + ")";
    return {};
}

std::string check_certificate(const std::string& ca_file, const std::string& cert_file, std::time_t now) {
    std::string why;
    Store st = ca_store(ca_file, now, why);
    if (!st) return why;
    Cert c = read_cert(cert_file, why);
    if (!c) return why;
    StoreCtx ctx(X509_STORE_CTX_new());
    if (!ctx || X509_STORE_CTX_init(ctx.get(), st.get(), c.get(), nullptr) != 1)
        return cert_file + ": " + openssl_errors();
    if (X509_verify_cert(ctx.get()) == 1) return {};
    const int err = X509_STORE_CTX_get_error(ctx.get());
    const int depth = X509_STORE_CTX_get_error_depth(ctx.get());
    std::string reason = X509_verify_cert_error_string(err);
    switch (err) {
        case X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT_LOCALLY:
        case X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT:
        case X509_V_ERR_CERT_SIGNATURE_FAILURE:
        case X509_V_ERR_DEPTH_ZERO_SELF_SIGNED_CERT:
            reason = "does not chain to the CA " + ca_file + " (" + reason + ")";
            break;
        case X509_V_ERR_CERT_HAS_EXPIRED: {
            std::tm tm{};
            reason = "has expired";
            if (ASN1_TIME_to_tm(X509_get0_notAfter(X509_STORE_CTX_get_current_cert(ctx.get())), &tm) == 1)
                reason += " (valid until " + utc_iso(timegm(&tm)) + " UTC)";
            break;
        }
        case X509_V_ERR_CERT_NOT_YET_VALID: {
            std::tm tm{};
            reason = "is not yet valid";
            if (ASN1_TIME_to_tm(X509_get0_notBefore(X509_STORE_CTX_get_current_cert(ctx.get())), &tm) == 1)
                reason += " (valid from " + utc_iso(timegm(&tm)) + " UTC)";
            break;
        }
        default: break;
    }
    // An error at depth 1 is the CA's own (expired CA).
    return depth == 0 ? cert_file + ": certificate " + reason : ca_file + ": the CA certificate " + reason;
}

std::string check_private_key(const std::string& cert_file, const std::string& key_file) {
    std::string why;
    Cert c = read_cert(cert_file, why);
    if (!c) return why;
    Key k = read_key(key_file, why);
    if (!k) return why;
    ERR_clear_error();
    if (X509_check_private_key(c.get(), k.get()) != 1) {
        ERR_clear_error();
        return key_file + ": the private key does not match the certificate " + cert_file;
    }
    return {};
}

std::string check_signed_document(const std::string& ca_file, const std::string& p7s_file, std::time_t now) {
    std::string content;
    return signed_document_content(ca_file, p7s_file, now, content);
}

std::string signed_document_content(const std::string& ca_file, const std::string& p7s_file, std::time_t now,
                                    std::string& content_out) {
    content_out.clear();
    std::string why;
    Store st = ca_store(ca_file, now, why);
    if (!st) return why;
    if (why = check_readable(p7s_file); !why.empty()) return why;
    ERR_clear_error();
    Bio in(BIO_new_file(p7s_file.c_str(), "r"));
    BIO* content = nullptr;
    P7 p7(in ? SMIME_read_PKCS7(in.get(), &content) : nullptr);
    Bio content_owner(content);
    if (!p7) return p7s_file + ": not an S/MIME signed document (" + openssl_errors() + ")";
    Bio out(BIO_new(BIO_s_mem()));
    if (PKCS7_verify(p7.get(), nullptr, st.get(), content, out.get(), PKCS7_TEXT) != 1)
        return p7s_file + ": the signature does not verify against the permissions CA " + ca_file + " (" +
               openssl_errors() + ")";
    char* d = nullptr;
    const long n = BIO_get_mem_data(out.get(), &d);
    content_out.assign(d, static_cast<std::size_t>(n));
    return {};
}

namespace {
// A decimal number of the documents (no sign, no exception: an overlong one is out of range).
std::optional<unsigned long long> decimal(const std::string& t) {
    unsigned long long v = 0;
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || p != t.data() + t.size()) return std::nullopt;
    return v;
}

bool block_names_domain(const std::string& in, std::uint32_t domain) {
    static const std::regex id("<id>\\s*([0-9]+)\\s*</id>");
    static const std::regex range("<id_range>([\\s\\S]*?)</id_range>");
    static const std::regex lo("<min>\\s*([0-9]+)\\s*</min>");
    static const std::regex hi("<max>\\s*([0-9]+)\\s*</max>");
    const std::sregex_iterator e;
    for (std::sregex_iterator i(in.begin(), in.end(), id); i != e; ++i)
        if (decimal((*i)[1].str()) == std::optional<unsigned long long>(domain)) return true;
    for (std::sregex_iterator r(in.begin(), in.end(), range); r != e; ++r) {
        const std::string rr = (*r)[1].str();
        std::smatch m;
        // an unreadable (overlong) bound: a minimum above every domain, a maximum above every domain
        const unsigned long long a = std::regex_search(rr, m, lo) ? decimal(m[1].str()).value_or(~0ULL) : 0;
        const unsigned long long z = std::regex_search(rr, m, hi) ? decimal(m[1].str()).value_or(~0ULL) : ~0ULL;
        if (domain >= a && domain <= z) return true;
    }
    return false;
}

// The text of <tag>…</tag> in x, trimmed ("" when absent).
std::string element(const std::string& x, const std::string& tag) {
    const std::regex r("<" + tag + ">\\s*([\\s\\S]*?)\\s*</" + tag + ">");
    std::smatch m;
    return std::regex_search(x, m, r) ? m[1].str() : std::string();
}
bool xsd_true(const std::string& v) { return v == "true" || v == "1" || v == "TRUE" || v == "True"; }
bool xsd_false(const std::string& v) { return v == "false" || v == "0" || v == "FALSE" || v == "False"; }
}  // namespace

bool names_domain(const std::string& xml, std::uint32_t domain) {
    // <domains> holds <id>N</id> and <id_range><min>A</min><max>B</max></id_range> (either bound
    // may be left out), per the DDS Security schema.
    static const std::regex block("<domains>([\\s\\S]*?)</domains>");
    for (std::sregex_iterator b(xml.begin(), xml.end(), block), e; b != e; ++b)
        if (block_names_domain((*b)[1].str(), domain)) return true;
    return false;
}

std::vector<std::string> command_topics(const Settings& s) {
    return {dds_topic_name(s.ns, s.cmd_vel_topic), dds_topic_name(s.ns, s.path_topic),
            dds_topic_name(s.ns, s.command_topic)};
}

std::string governance_problem(const std::string& xml, std::uint32_t domain,
                               const std::vector<std::string>& command_topics) {
    static const std::regex rule_re("<domain_rule>([\\s\\S]*?)</domain_rule>");
    static const std::regex topic_rule_re("<topic_rule>([\\s\\S]*?)</topic_rule>");
    const std::string d = std::to_string(domain);
    for (std::sregex_iterator r(xml.begin(), xml.end(), rule_re), e; r != e; ++r) {
        const std::string rule = (*r)[1].str();
        if (!block_names_domain(element(rule, "domains"), domain)) continue;  // the first rule of the domain applies
        if (!xsd_false(element(rule, "allow_unauthenticated_participants")))
            return "the rule of domain " + d +
                   " does not set allow_unauthenticated_participants false (a peer without a certificate could join)";
        if (!xsd_true(element(rule, "enable_join_access_control")))
            return "the rule of domain " + d +
                   " does not set enable_join_access_control true (any certified peer could join)";
        for (const std::string& topic : command_topics) {
            bool matched = false;
            for (std::sregex_iterator t(rule.begin(), rule.end(), topic_rule_re); t != e && !matched; ++t) {
                const std::string tr = (*t)[1].str();
                if (fnmatch(element(tr, "topic_expression").c_str(), topic.c_str(), 0) != 0) continue;
                matched = true;
                if (!xsd_true(element(tr, "enable_write_access_control")))
                    return "the topic rule for " + topic +
                           " does not set enable_write_access_control true (anyone admitted could command the robot)";
                if (element(tr, "data_protection_kind") != "ENCRYPT")
                    return "the topic rule for " + topic +
                           " does not set data_protection_kind ENCRYPT (commands readable or forgeable on the network)";
            }
            if (!matched) return "no topic rule matches " + topic + " (its writers would not be access controlled)";
        }
        return {};
    }
    return "no domain rule names domain " + d;
}

std::string check_security(const SecuritySettings& s, std::time_t now, std::optional<std::uint32_t> domain_id,
                           const std::vector<std::string>& command_topics) {
    if (const std::string why = enclave_problem(s.enclave); !why.empty())
        return "dds.security.enclave = '" + s.enclave + "': " + why;
    if (!s.plugin_dir.empty())
        for (const char* lib : {"auth", "ac", "crypto"})
            if (std::string why = check_readable(s.plugin_dir + "/libdds_security_" + lib + ".so"); !why.empty())
                return "dds.security.plugin_dir: " + why;
    const SecurityFiles f = security_files(s);
    for (const std::string* file :
         {&f.identity_ca, &f.permissions_ca, &f.certificate, &f.private_key, &f.governance, &f.permissions})
        if (std::string why = check_readable(*file); !why.empty()) return why;
    if (std::string why = check_certificate(f.identity_ca, f.certificate, now); !why.empty()) return why;
    if (std::string why = check_private_key(f.certificate, f.private_key); !why.empty()) return why;
    for (const std::string* doc : {&f.governance, &f.permissions}) {
        std::string content;
        if (std::string why = signed_document_content(f.permissions_ca, *doc, now, content); !why.empty()) return why;
        if (domain_id && !names_domain(content, *domain_id))
            return *doc + ": names no rule for DDS domain " + std::to_string(*domain_id) +
                   " (dds.domain_id; `ddmr keys --domain`)";
        if (doc == &f.governance && domain_id && !command_topics.empty())
            if (std::string why = governance_problem(content, *domain_id, command_topics); !why.empty())
                return *doc + ": " + why + " (docs/ros2.md \"Security\")";
    }
    return {};
}

// ---- `ddmr keys` ----

namespace {

std::string topic(const Settings& s, const std::string& name) { return dds_topic_name(s.ns, name); }

[[noreturn]] void fail(const std::string& what) { throw KeysError(what + ": " + openssl_errors()); }

Key new_key() {
    Key k(EVP_EC_gen("prime256v1"));  // SROS2's and Cyclone's ECDSA P-256
    if (!k) fail("ddmr keys: EC key generation");
    return k;
}

void add_ext(X509* x, X509* issuer, int nid, const char* value) {
    X509V3_CTX ctx;
    X509V3_set_ctx_nodb(&ctx);
    X509V3_set_ctx(&ctx, issuer, x, nullptr, nullptr, 0);
    X509_EXTENSION* e = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
    if (!e) fail(std::string("ddmr keys: certificate extension ") + value);
    X509_add_ext(x, e, -1);
    X509_EXTENSION_free(e);
}

// A certificate of `key` named CN=cn, signed by issuer_key (issuer null: self-signed CA).
Cert make_cert(const std::string& cn, EVP_PKEY* key, X509* issuer, EVP_PKEY* issuer_key, std::time_t from,
               std::time_t to, bool ca) {
    Cert x(X509_new());
    X509_set_version(x.get(), 2);
    std::random_device rd;
    std::uint64_t serial = (static_cast<std::uint64_t>(rd()) << 31) ^ rd();
    ASN1_INTEGER_set_uint64(X509_get_serialNumber(x.get()), serial & 0x7fffffffffffffffULL);
    ASN1_TIME_set(X509_getm_notBefore(x.get()), from);
    ASN1_TIME_set(X509_getm_notAfter(x.get()), to);
    X509_set_pubkey(x.get(), key);
    X509_NAME* name = X509_get_subject_name(x.get());
    X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_UTF8, reinterpret_cast<const unsigned char*>(cn.c_str()), -1, -1,
                               0);
    X509_set_issuer_name(x.get(), issuer ? X509_get_subject_name(issuer) : name);
    X509* iss = issuer ? issuer : x.get();
    add_ext(x.get(), iss, NID_subject_key_identifier, "hash");
    add_ext(x.get(), iss, NID_authority_key_identifier, "keyid:always");
    if (ca) {
        add_ext(x.get(), iss, NID_basic_constraints, "critical,CA:TRUE");
        add_ext(x.get(), iss, NID_key_usage, "critical,keyCertSign,cRLSign,digitalSignature");
    } else {
        add_ext(x.get(), iss, NID_basic_constraints, "critical,CA:FALSE");
        add_ext(x.get(), iss, NID_key_usage, "critical,digitalSignature,keyAgreement");
    }
    if (X509_sign(x.get(), issuer_key, EVP_sha256()) <= 0) fail("ddmr keys: signing the certificate of " + cn);
    return x;
}

// Created with its mode (a private key is never readable by others, not even for a moment), never
// over an existing file or through a symbolic link.
void write_file(const fs::path& p, const std::string& data, mode_t mode) {
    const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, mode);
    if (fd < 0) throw KeysError("ddmr keys: cannot create " + p.string() + ": " + std::strerror(errno));
    std::size_t done = 0;
    while (done < data.size()) {
        const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            const int e = errno;
            ::close(fd);
            throw KeysError("ddmr keys: cannot write " + p.string() + ": " + std::strerror(e));
        }
        done += static_cast<std::size_t>(n);
    }
    if (::fchmod(fd, mode) != 0 || ::close(fd) != 0)  // the umask may have taken bits the mode asks for
        throw KeysError("ddmr keys: chmod " + p.string() + ": " + std::strerror(errno));
}

std::string pem_cert(X509* x) {
    Bio b(BIO_new(BIO_s_mem()));
    PEM_write_bio_X509(b.get(), x);
    char* d = nullptr;
    const long n = BIO_get_mem_data(b.get(), &d);
    return std::string(d, static_cast<std::size_t>(n));
}
std::string pem_key(EVP_PKEY* k) {
    Bio b(BIO_new(BIO_s_mem()));
    PEM_write_bio_PrivateKey(b.get(), k, nullptr, nullptr, 0, nullptr, nullptr);
    char* d = nullptr;
    const long n = BIO_get_mem_data(b.get(), &d);
    return std::string(d, static_cast<std::size_t>(n));
}

// `openssl smime -sign -text`: a clear-signed (detached) S/MIME message, as SROS2 writes it and
// Cyclone's access control plugin reads it.
std::string smime_sign(const std::string& doc, X509* signer, EVP_PKEY* key) {
    Bio in(BIO_new_mem_buf(doc.data(), static_cast<int>(doc.size())));
    P7 p7(PKCS7_sign(signer, key, nullptr, in.get(), PKCS7_DETACHED | PKCS7_TEXT | PKCS7_STREAM));
    if (!p7) fail("ddmr keys: S/MIME signing");
    Bio data(BIO_new_mem_buf(doc.data(), static_cast<int>(doc.size())));
    Bio out(BIO_new(BIO_s_mem()));
    if (SMIME_write_PKCS7(out.get(), p7.get(), data.get(), PKCS7_DETACHED | PKCS7_TEXT | PKCS7_STREAM) != 1)
        fail("ddmr keys: writing the S/MIME document");
    char* d = nullptr;
    const long n = BIO_get_mem_data(out.get(), &d);
    return std::string(d, static_cast<std::size_t>(n));
}

std::string xml_topics(const std::vector<std::string>& t, const char* indent) {
    std::string o;
    for (const std::string& n : t) o += std::string(indent) + "<topic>" + n + "</topic>\n";
    return o;
}

}  // namespace

KeystoreSpec default_keystore(const std::string& dir, const Settings& s, std::time_t now, double days) {
    KeystoreSpec k;
    k.dir = dir;
    k.domain_id = s.domain_id;
    k.not_before = now - 60;  // a minute of clock skew between the machines
    k.not_after = now + static_cast<std::time_t>(days * 86400.0);
    const std::vector<std::string> commands = command_topics(s);
    std::vector<std::string> state{topic(s, s.odom_topic),         topic(s, s.tf_topic),
                                   topic(s, s.joint_states_topic), topic(s, s.diagnostics_topic),
                                   topic(s, s.record_topic),       topic(s, s.record_topic + "/columns")};
    k.protected_topics = commands;
    k.enclaves.push_back({"/ddmr/firmware", state, commands});
    std::vector<std::string> op_sub = state;
    op_sub.insert(op_sub.end(), commands.begin(), commands.end());  // the console may watch the commands too
    k.enclaves.push_back({"/ddmr/operator", commands, op_sub});
    k.enclaves.push_back({"/ddmr/planner", {commands[0], commands[1]}, state});
    k.enclaves.push_back({"/ddmr/viewer", {}, state});
    return k;
}

std::string governance_xml(const KeystoreSpec& spec) {
    const std::string id = std::to_string(spec.domain_id);
    std::string x =
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
        "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
        "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-Security/20170801/"
        "omg_shared_ca_governance.xsd\">\n"
        "  <domain_access_rules>\n"
        "    <domain_rule>\n"
        "      <domains><id>" +
        id +
        "</id></domains>\n"
        "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
        "      <enable_join_access_control>true</enable_join_access_control>\n"
        "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
        "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
        "      <rtps_protection_kind>SIGN</rtps_protection_kind>\n"
        "      <topic_access_rules>\n";
    const auto rule = [&x](const std::string& expr, const char* kind) {
        x += "        <topic_rule>\n"
             "          <topic_expression>" +
             expr +
             "</topic_expression>\n"
             "          <enable_discovery_protection>true</enable_discovery_protection>\n"
             "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
             "          <enable_read_access_control>true</enable_read_access_control>\n"
             "          <enable_write_access_control>true</enable_write_access_control>\n"
             "          <metadata_protection_kind>" +
             kind +
             "</metadata_protection_kind>\n"
             "          <data_protection_kind>" +
             kind +
             "</data_protection_kind>\n"
             "        </topic_rule>\n";
    };
    for (const std::string& t : spec.protected_topics) rule(t, "ENCRYPT");
    rule("*", "ENCRYPT");  // everything else too (state: odometry is a position)
    x += "      </topic_access_rules>\n"
         "    </domain_rule>\n"
         "  </domain_access_rules>\n"
         "</dds>\n";
    return x;
}

std::string permissions_xml(const KeystoreSpec& spec, const EnclaveGrant& g) {
    std::string x =
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
        "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
        "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-Security/20170801/"
        "omg_shared_ca_permissions.xsd\">\n"
        "  <permissions>\n"
        "    <grant name=\"" +
        g.enclave +
        "\">\n"
        "      <subject_name>CN=" +
        g.enclave +
        "</subject_name>\n"
        "      <validity>\n"
        "        <not_before>" +
        utc_iso(spec.not_before) +
        "</not_before>\n"
        "        <not_after>" +
        utc_iso(spec.not_after) +
        "</not_after>\n"
        "      </validity>\n"
        "      <allow_rule>\n"
        "        <domains><id>" +
        std::to_string(spec.domain_id) + "</id></domains>\n";
    if (!g.publish.empty())
        x += "        <publish>\n          <topics>\n" + xml_topics(g.publish, "            ") +
             "          </topics>\n        </publish>\n";
    if (!g.subscribe.empty())
        x += "        <subscribe>\n          <topics>\n" + xml_topics(g.subscribe, "            ") +
             "          </topics>\n        </subscribe>\n";
    x += "      </allow_rule>\n"
         "      <default>DENY</default>\n"
         "    </grant>\n"
         "  </permissions>\n"
         "</dds>\n";
    return x;
}

void create_keystore(const KeystoreSpec& spec) {
    fs::path dir = fs::absolute(fs::path(spec.dir)).lexically_normal();
    if (dir.filename().empty()) dir = dir.parent_path();  // "ks/": the folder ks, not a name inside it
    std::error_code ec;
    if (fs::symlink_status(dir, ec).type() != fs::file_type::not_found)
        throw KeysError("ddmr keys: " + dir.string() +
                        " exists: a keystore is never overwritten (remove it, or name another folder)");
    if (!(spec.not_after > spec.not_before)) throw KeysError("ddmr keys: the validity period is empty");
    for (const EnclaveGrant& g : spec.enclaves)
        if (const std::string why = enclave_problem(g.enclave); !why.empty())
            throw KeysError("ddmr keys: enclave '" + g.enclave + "': " + why);
    // Built in a sibling folder, renamed into place at the end.
    const fs::path tmp = dir.parent_path() / ("." + dir.filename().string() + ".new-" + std::to_string(::getpid()));
    fs::remove_all(tmp, ec);
    try {
        // Private while it is built (nobody else may open a key in it meanwhile); as a keystore
        // is (owner writes, all read the public parts) when it is renamed into place.
        fs::create_directories(tmp.parent_path());
        if (!fs::create_directory(tmp)) throw KeysError("ddmr keys: " + tmp.string() + " exists");
        fs::permissions(tmp, fs::perms::owner_all, fs::perm_options::replace);
        fs::create_directories(tmp / "public");
        fs::create_directories(tmp / "private");
        fs::create_directories(tmp / "enclaves");
        fs::permissions(tmp / "private", fs::perms::owner_all, fs::perm_options::replace);
        const Key id_key = new_key(), perm_key = new_key();
        const Cert id_ca = make_cert(spec.ca_name + " identity CA", id_key.get(), nullptr, id_key.get(),
                                     spec.not_before, spec.not_after, true);
        const Cert perm_ca = make_cert(spec.ca_name + " permissions CA", perm_key.get(), nullptr, perm_key.get(),
                                       spec.not_before, spec.not_after, true);
        write_file(tmp / "public" / "identity_ca.cert.pem", pem_cert(id_ca.get()), 0644);
        write_file(tmp / "public" / "permissions_ca.cert.pem", pem_cert(perm_ca.get()), 0644);
        write_file(tmp / "private" / "identity_ca.key.pem", pem_key(id_key.get()), 0600);
        write_file(tmp / "private" / "permissions_ca.key.pem", pem_key(perm_key.get()), 0600);
        const std::string gov = governance_xml(spec);
        write_file(tmp / "enclaves" / "governance.xml", gov, 0644);
        write_file(tmp / "enclaves" / "governance.p7s", smime_sign(gov, perm_ca.get(), perm_key.get()), 0644);
        for (const EnclaveGrant& g : spec.enclaves) {
            const fs::path rel = fs::path(g.enclave.substr(1));
            const fs::path e = tmp / "enclaves" / rel;
            fs::create_directories(e);
            const Key k = new_key();
            const Cert c =
                make_cert(g.enclave, k.get(), id_ca.get(), id_key.get(), spec.not_before, spec.not_after, false);
            write_file(e / "cert.pem", pem_cert(c.get()), 0644);
            write_file(e / "key.pem", pem_key(k.get()), 0600);
            const std::string perm = permissions_xml(spec, g);
            write_file(e / "permissions.xml", perm, 0644);
            write_file(e / "permissions.p7s", smime_sign(perm, perm_ca.get(), perm_key.get()), 0644);
            // As SROS2: the CAs and the governance also in the enclave (rmw reads them there).
            fs::path up;  // from enclaves/<rel> up to the keystore
            for (auto it = rel.begin(); it != rel.end(); ++it) up /= "..";
            fs::create_symlink(up / ".." / "public" / "identity_ca.cert.pem", e / "identity_ca.cert.pem");
            fs::create_symlink(up / ".." / "public" / "permissions_ca.cert.pem", e / "permissions_ca.cert.pem");
            fs::create_symlink(up / "governance.p7s", e / "governance.p7s");
        }
        fs::permissions(tmp,
                        fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                            fs::perms::others_exec,
                        fs::perm_options::replace);
        fs::rename(tmp, dir);
    } catch (const fs::filesystem_error& e) {
        fs::remove_all(tmp, ec);
        throw KeysError(std::string("ddmr keys: ") + e.what());
    } catch (...) {
        fs::remove_all(tmp, ec);
        throw;
    }
}

}  // namespace ddmr::dds
