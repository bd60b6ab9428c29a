// Steppable expedited SDO client; see sdo_client.hpp.
#include "ddmr/cia402/sdo_client.hpp"

namespace ddmr::cia402 {

CanFrame SdoClient::begin_download(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                   std::uint8_t size, std::int64_t now_ns) noexcept {
    node_ = node;
    index_ = index;
    sub_ = sub;
    upload_ = false;
    expected_size_ = size;
    request_ = encode_sdo_download(node, index, sub, value, size);
    status_ = Status::busy;
    attempts_ = 1;
    deadline_ns_ = now_ns + timeout_ns_;
    value_ = 0;
    value_size_ = 0;
    abort_code_ = 0;
    local_abort_ = false;
    return request_;
}

CanFrame SdoClient::begin_upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint8_t expected_size,
                                 std::int64_t now_ns) noexcept {
    node_ = node;
    index_ = index;
    sub_ = sub;
    upload_ = true;
    expected_size_ = expected_size;
    request_ = encode_sdo_upload(node, index, sub);
    status_ = Status::busy;
    attempts_ = 1;
    deadline_ns_ = now_ns + timeout_ns_;
    value_ = 0;
    value_size_ = 0;
    abort_code_ = 0;
    local_abort_ = false;
    return request_;
}

bool SdoClient::on_frame(const CanFrame& f) noexcept {
    if (status_ != Status::busy) return false;
    if (f.id != sdo_response_id(node_)) return false;
    const Decoded<SdoMessage> d = decode_sdo_response(f);
    if (!d.ok()) {
        // Our server answered with something we cannot take (segmented upload, garbage):
        // the transfer cannot succeed; treat as a protocol error rather than waiting.
        if (d.error == DecodeError::wrong_id) return false;
        if (can::get_u16(f.data, 1) != index_ || f.data[3] != sub_) return false;
        status_ = Status::aborted;
        abort_code_ = abort_code::kCommandSpecifier;
        local_abort_ = true;
        return true;
    }
    const SdoMessage& m = d.value;
    if (m.index != index_ || m.sub != sub_) return false;
    switch (m.kind) {
        case SdoKind::abort:
            status_ = Status::aborted;
            abort_code_ = m.data;
            return true;
        case SdoKind::download_response:
            if (upload_) return false;
            status_ = Status::done;
            return true;
        case SdoKind::upload_response:
            if (!upload_) return false;
            if (expected_size_ != 0 && m.size != 0 && m.size != expected_size_) {
                status_ = Status::aborted;
                abort_code_ = abort_code::kTypeMismatch;
                local_abort_ = true;
                return true;
            }
            value_ = m.data;
            value_size_ = m.size;
            status_ = Status::done;
            return true;
        default: return false;
    }
}

bool SdoClient::poll(std::int64_t now_ns, CanFrame& out) noexcept {
    if (status_ != Status::busy) return false;
    if (now_ns < deadline_ns_) return false;
    if (attempts_ <= retries_) {
        ++attempts_;
        deadline_ns_ = now_ns + timeout_ns_;
        out = request_;
        return true;
    }
    status_ = Status::timed_out;
    abort_code_ = abort_code::kTimeout;
    out = encode_sdo_client_abort(node_, index_, sub_, abort_code::kTimeout);
    return true;
}

}  // namespace ddmr::cia402
