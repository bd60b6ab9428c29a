// Byte-for-byte tests of the pure CANopen / CiA 402 codecs against hand-written frames
// (docs/can-protocols.md §2). Expected bytes are literals here, never produced by the code under test.
#include <gtest/gtest.h>

#include "ddmr/cia402/protocol.hpp"
#include "test_support.hpp"

namespace ddmr::cia402 {
namespace {

using test::frame;
using test::str;

// --- NMT -------------------------------------------------------------------------------------
TEST(Nmt, EncodesEveryCommandAndNodeZeroMeansAll) {
    EXPECT_EQ(str(encode_nmt(NmtCommand::start, 1)), "000#0101");
    EXPECT_EQ(str(encode_nmt(NmtCommand::stop, 2)), "000#0202");
    EXPECT_EQ(str(encode_nmt(NmtCommand::enter_pre_operational, 0x7F)), "000#807F");
    EXPECT_EQ(str(encode_nmt(NmtCommand::reset_node, 0)), "000#8100");
    EXPECT_EQ(str(encode_nmt(NmtCommand::reset_communication, 3)), "000#8203");
}

TEST(Nmt, DecodesRequestsAndRejectsBadOnes) {
    const auto d = decode_nmt(frame("000#8200"));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.command, NmtCommand::reset_communication);
    EXPECT_EQ(d.value.node, 0);
    EXPECT_EQ(decode_nmt(frame("000#01")).error, DecodeError::wrong_dlc);
    EXPECT_EQ(decode_nmt(frame("000#0301")).error, DecodeError::bad_value);  // no command 0x03
    EXPECT_EQ(decode_nmt(frame("000#0180")).error, DecodeError::bad_value);  // node 128
    EXPECT_EQ(decode_nmt(frame("001#0101")).error, DecodeError::wrong_id);
}

// --- SYNC ------------------------------------------------------------------------------------
TEST(Sync, IsAnEmptyFrameOn080) {
    EXPECT_EQ(str(encode_sync()), "080#");
    EXPECT_TRUE(decode_sync(frame("080#")).ok());
    const auto c = decode_sync(frame("080#05"));
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c.value, 5);
    EXPECT_EQ(decode_sync(frame("080#F1")).error, DecodeError::bad_value);  // counter 241
    EXPECT_EQ(decode_sync(frame("080#0102")).error, DecodeError::wrong_dlc);
    EXPECT_EQ(decode_sync(frame("081#")).error, DecodeError::wrong_id);
}

// --- heartbeat -------------------------------------------------------------------------------
TEST(Heartbeat, EncodesStateByte) {
    EXPECT_EQ(str(encode_heartbeat(1, NmtState::boot_up)), "701#00");
    EXPECT_EQ(str(encode_heartbeat(2, NmtState::stopped)), "702#04");
    EXPECT_EQ(str(encode_heartbeat(0x10, NmtState::operational)), "710#05");
    EXPECT_EQ(str(encode_heartbeat(0x7F, NmtState::pre_operational)), "77F#7F");
}

TEST(Heartbeat, DecodesAndRejectsImpossibleStates) {
    auto d = decode_heartbeat(frame("705#7F"));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.node, 5);
    EXPECT_EQ(d.value.state, NmtState::pre_operational);
    d = decode_heartbeat(frame("701#00"));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.state, NmtState::boot_up);
    EXPECT_EQ(decode_heartbeat(frame("701#12")).error, DecodeError::bad_value);
    EXPECT_EQ(decode_heartbeat(frame("701#0500")).error, DecodeError::wrong_dlc);
    EXPECT_EQ(decode_heartbeat(frame("701#")).error, DecodeError::wrong_dlc);
    EXPECT_EQ(decode_heartbeat(frame("700#05")).error, DecodeError::wrong_id);  // node 0
    EXPECT_EQ(decode_heartbeat(frame("701#R")).error, DecodeError::wrong_id);
}

// --- EMCY ------------------------------------------------------------------------------------
TEST(Emcy, EncodesCodeRegisterAndVendorBytes) {
    Emcy e;
    e.node = 3;
    e.error_code = 0x2310;
    e.error_register = 0x03;
    e.vendor[0] = 0xAA;
    e.vendor[4] = 0x55;
    EXPECT_EQ(str(encode_emcy(e)), "083#102303AA00000055");
}

TEST(Emcy, DecodesAndChecksDlc) {
    const auto d = decode_emcy(frame("081#1032810102030405"));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.node, 1);
    EXPECT_EQ(d.value.error_code, 0x3210);
    EXPECT_EQ(d.value.error_register, 0x81);
    EXPECT_EQ(d.value.vendor[0], 0x01);
    EXPECT_EQ(d.value.vendor[4], 0x05);
    EXPECT_EQ(decode_emcy(frame("081#10328101")).error, DecodeError::wrong_dlc);
    EXPECT_EQ(decode_emcy(frame("080#1032810102030405")).error, DecodeError::wrong_id);  // that is SYNC
    EXPECT_EQ(decode_emcy(frame("101#1032810102030405")).error, DecodeError::wrong_id);
}

// --- SDO client side -------------------------------------------------------------------------
// The host as heartbeat producer and the drive's consumer of it (CiA 301 0x1016, CiA 402 0x6007,
// EMCY 0x8130), hand-written from docs/can-protocols.md §2.
TEST(HostHeartbeat, ConsumerEntryAbortOptionAndTheirFrames) {
    // 0x1016:01 UNSIGNED32 = producer node << 16 | time [ms]: node 127, 300 ms = 0x007F012C
    EXPECT_EQ(object::kHeartbeatConsumer, 0x1016);
    EXPECT_EQ(heartbeat_consumer_entry(127, 300), 0x007F012Cu);
    EXPECT_EQ(heartbeat_consumer_node(0x007F012Cu), 127);
    EXPECT_EQ(heartbeat_consumer_time_ms(0x007F012Cu), 300);
    // expedited download of 4 bytes: command 0x23, index little-endian, sub, data little-endian
    EXPECT_EQ(str(encode_sdo_download(1, object::kHeartbeatConsumer, 1, heartbeat_consumer_entry(127, 300), 4)),
              "601#231610012C017F00");
    EXPECT_EQ(str(encode_sdo_upload(1, object::kHeartbeatConsumer, 1)), "601#4016100100000000");
    // 0x6007 INTEGER16 abort connection option code: 2 bytes, command 0x2B; 3 = quick stop
    EXPECT_EQ(object::kAbortConnection, 0x6007);
    EXPECT_EQ(str(encode_sdo_download(2, object::kAbortConnection, 0, 3, 2)), "602#2B07600003000000");
    EXPECT_EQ(str(encode_sdo_download(1, 0x6807, 0, 1, 2)), "601#2B07680001000000");
    // the host's heartbeat: 0x700 + 127, state 0x05 operational
    EXPECT_EQ(str(encode_heartbeat(127, NmtState::operational)), "77F#05");
    // EMCY of a heartbeat consumer timeout: 0x8130 little-endian, error register 0x11
    Emcy e;
    e.node = 1;
    e.error_code = kEmcyHeartbeatLost;
    e.error_register = 0x11;
    EXPECT_EQ(str(encode_emcy(e)), "081#3081110000000000");
}

TEST(SdoClientSide, DownloadRequestsPerSize) {
    // docs/can-protocols.md: 601#2F60600003000000 sets 0x6060 = 3 on node 1.
    EXPECT_EQ(str(encode_sdo_download(1, 0x6060, 0, 3, 1)), "601#2F60600003000000");
    EXPECT_EQ(str(encode_sdo_download(1, 0x1017, 0, 100, 2)), "601#2B17100064000000");
    EXPECT_EQ(str(encode_sdo_download(2, 0x2000, 1, 0x123456, 3)), "602#2700200156341200");
    EXPECT_EQ(str(encode_sdo_download(1, 0x1800, 1, 0x80000181, 4)), "601#2300180181010080");
    // bytes beyond the size are zero
    EXPECT_EQ(str(encode_sdo_download(1, 0x6040, 0, 0xFFFF000F, 2)), "601#2B4060000F000000");
}

TEST(SdoClientSide, UploadRequestAndAbort) {
    EXPECT_EQ(str(encode_sdo_upload(1, 0x6041, 0)), "601#4041600000000000");
    EXPECT_EQ(str(encode_sdo_upload(0x7F, 0x6064, 2)), "67F#4064600200000000");
    EXPECT_EQ(str(encode_sdo_client_abort(1, 0x6060, 0, 0x05040000)), "601#8060600000000405");
}

TEST(SdoClientSide, DecodesDownloadResponse) {
    // docs/can-protocols.md: answered 581#6060600000000000.
    const auto d = decode_sdo_response(frame("581#6060600000000000"));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.kind, SdoKind::download_response);
    EXPECT_EQ(d.value.node, 1);
    EXPECT_EQ(d.value.index, 0x6060);
    EXPECT_EQ(d.value.sub, 0);
}

TEST(SdoClientSide, DecodesUploadResponsesOfEverySize) {
    auto d = decode_sdo_response(frame("582#4F616000FA000000"));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.kind, SdoKind::upload_response);
    EXPECT_EQ(d.value.size, 1);
    EXPECT_EQ(d.value.data, 0xFAu);
    d = decode_sdo_response(frame("581#4B41600037020000"));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.size, 2);
    EXPECT_EQ(d.value.data, 0x0237u);
    d = decode_sdo_response(frame("581#47002001AABBCCDD"));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.size, 3);
    EXPECT_EQ(d.value.data, 0xCCBBAAu);  // the 4th byte is not part of the value
    d = decode_sdo_response(frame("581#43766000D0070000"));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.size, 4);
    EXPECT_EQ(d.value.data, 2000u);
    EXPECT_EQ(d.value.index, 0x6076);
    d = decode_sdo_response(frame("581#4200100092010200"));  // expedited, size not indicated
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.size, 0);
    EXPECT_EQ(d.value.data, 0x00020192u);
}

TEST(SdoClientSide, DecodesAbortCode) {
    const auto d = decode_sdo_response(frame("582#8060600030000906"));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.kind, SdoKind::abort);
    EXPECT_EQ(d.value.node, 2);
    EXPECT_EQ(d.value.data, 0x06090030u);
    EXPECT_STREQ(sdo_abort_name(d.value.data), "value range of parameter exceeded");
}

TEST(SdoClientSide, RejectsWhatIsNotAnExpeditedResponse) {
    EXPECT_EQ(decode_sdo_response(frame("581#60606000000000")).error, DecodeError::wrong_dlc);
    EXPECT_EQ(decode_sdo_response(frame("581#4164600004000000")).error, DecodeError::unsupported);  // segmented upload
    EXPECT_EQ(decode_sdo_response(frame("581#6160600000000000")).error, DecodeError::bad_value);    // reserved bits
    EXPECT_EQ(decode_sdo_response(frame("581#E060600000000000")).error, DecodeError::bad_value);
    EXPECT_EQ(decode_sdo_response(frame("601#6060600000000000")).error, DecodeError::wrong_id);  // a request id
    EXPECT_EQ(decode_sdo_response(frame("580#6060600000000000")).error, DecodeError::wrong_id);  // node 0
}

// --- SDO server side (for the simulated drives) ----------------------------------------------
TEST(SdoServerSide, EncodesResponses) {
    EXPECT_EQ(str(encode_sdo_download_response(1, 0x6060, 0)), "581#6060600000000000");
    EXPECT_EQ(str(encode_sdo_upload_response(1, 0x6041, 0, 0x0237, 2)), "581#4B41600037020000");
    EXPECT_EQ(str(encode_sdo_upload_response(1, 0x6061, 0, 10, 1)), "581#4F6160000A000000");
    EXPECT_EQ(str(encode_sdo_upload_response(3, 0x6076, 0, 2000, 4)), "583#43766000D0070000");
    EXPECT_EQ(str(encode_sdo_server_abort(2, 0x6060, 0, 0x06090030)), "582#8060600030000906");
}

TEST(SdoServerSide, DecodesRequests) {
    auto d = decode_sdo_request(frame("601#2F60600003000000"));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.kind, SdoKind::download_request);
    EXPECT_EQ(d.value.node, 1);
    EXPECT_EQ(d.value.index, 0x6060);
    EXPECT_EQ(d.value.size, 1);
    EXPECT_EQ(d.value.data, 3u);
    d = decode_sdo_request(frame("601#2B4060000F00FFFF"));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.size, 2);
    EXPECT_EQ(d.value.data, 0x000Fu);
    d = decode_sdo_request(frame("605#23001A0120006460"));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.sub, 1);
    EXPECT_EQ(d.value.data, 0x60640020u);
    d = decode_sdo_request(frame("601#4041600000000000"));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.kind, SdoKind::upload_request);
    d = decode_sdo_request(frame("601#8060600000000405"));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.kind, SdoKind::abort);
    EXPECT_EQ(d.value.data, 0x05040000u);
    EXPECT_EQ(decode_sdo_request(frame("601#2160600004000000")).error, DecodeError::unsupported);  // segmented download
    EXPECT_EQ(decode_sdo_request(frame("601#0060600000000000")).error, DecodeError::unsupported);  // download segment
    EXPECT_EQ(decode_sdo_request(frame("601#4141600000000000")).error, DecodeError::bad_value);
    EXPECT_EQ(decode_sdo_request(frame("601#2F606000")).error, DecodeError::wrong_dlc);
    EXPECT_EQ(decode_sdo_request(frame("581#2F60600003000000")).error, DecodeError::wrong_id);
}

TEST(SdoAbortNames, StandardTable) {
    EXPECT_STREQ(sdo_abort_name(0x05040000), "SDO protocol timed out");
    EXPECT_STREQ(sdo_abort_name(0x06020000), "object does not exist in the object dictionary");
    EXPECT_STREQ(sdo_abort_name(0x06090011), "sub-index does not exist");
    EXPECT_STREQ(sdo_abort_name(0x06010002), "attempt to write a read only object");
    EXPECT_STREQ(sdo_abort_name(0x06040041), "object cannot be mapped to the PDO");
    EXPECT_STREQ(sdo_abort_name(0x08000022),
                 "data cannot be transferred or stored to the application because of the present device state");
    EXPECT_STREQ(sdo_abort_name(0x12345678), "unknown abort code");
}

// --- CiA 402 ---------------------------------------------------------------------------------
TEST(Statusword, DecodesEveryStateWithTheDocumentedMasks) {
    EXPECT_EQ(decode_statusword(0x0000), DriveState::not_ready_to_switch_on);
    EXPECT_EQ(decode_statusword(0x0040), DriveState::switch_on_disabled);
    EXPECT_EQ(decode_statusword(0x0250), DriveState::switch_on_disabled);  // voltage + remote bits ignored
    EXPECT_EQ(decode_statusword(0x0021), DriveState::ready_to_switch_on);
    EXPECT_EQ(decode_statusword(0x0231), DriveState::ready_to_switch_on);
    EXPECT_EQ(decode_statusword(0x0023), DriveState::switched_on);
    EXPECT_EQ(decode_statusword(0x0027), DriveState::operation_enabled);
    EXPECT_EQ(decode_statusword(0x0637), DriveState::operation_enabled);
    EXPECT_EQ(decode_statusword(0x0007), DriveState::quick_stop_active);
    EXPECT_EQ(decode_statusword(0x000F), DriveState::fault_reaction_active);
    EXPECT_EQ(decode_statusword(0x0008), DriveState::fault);
    EXPECT_EQ(decode_statusword(0x0218), DriveState::fault);
    // Bit 6 (switch on disabled) set together with bit 5 of ready: masks say not "ready".
    EXPECT_EQ(decode_statusword(0x0061), DriveState::unknown);
    EXPECT_EQ(decode_statusword(0x0001), DriveState::unknown);
}

TEST(Controlword, CommandValues) {
    EXPECT_EQ(controlword::kShutdown, 0x0006);
    EXPECT_EQ(controlword::kSwitchOn, 0x0007);
    EXPECT_EQ(controlword::kEnableOperation, 0x000F);
    EXPECT_EQ(controlword::kDisableVoltage, 0x0000);
    EXPECT_EQ(controlword::kQuickStop, 0x0002);
    EXPECT_EQ(controlword::kDisableOperation, 0x0007);
    EXPECT_EQ(controlword::kFaultReset, 0x0080);
}

TEST(PdoMapping, EntryEncoding) {
    EXPECT_EQ(pdo_mapping_entry(0x6040, 0, 16), 0x60400010u);  // controlword, docs/can-protocols.md
    EXPECT_EQ(pdo_mapping_entry(0x6064, 0, 32), 0x60640020u);
    EXPECT_EQ(pdo_mapping_entry(0x6071, 2, 16), 0x60710210u);
}

PdoMap rpdo_single() {
    PdoMap m;
    m.count = 2;
    m.entry[0] = {{0x6040, 0}, Signal::controlword, 1};
    m.entry[1] = {{0x6071, 0}, Signal::target_torque, 1};
    return m;
}
PdoMap tpdo_pos_vel() {
    PdoMap m;
    m.count = 2;
    m.entry[0] = {{0x6064, 0}, Signal::position_actual, 1};
    m.entry[1] = {{0x606C, 0}, Signal::velocity_actual, 1};
    return m;
}
PdoMap tpdo_sw_torque() {
    PdoMap m;
    m.count = 2;
    m.entry[0] = {{0x6041, 0}, Signal::statusword, 1};
    m.entry[1] = {{0x6077, 0}, Signal::torque_actual, 1};
    return m;
}

TEST(Pdo, RpdoControlwordAndTargetTorque) {
    RpdoValues v;
    v.controlword[0] = 0x000F;
    v.target_torque[0] = -500;  // 0xFE0C
    EXPECT_EQ(str(encode_rpdo(0x201, rpdo_single(), v)), "201#0F000CFE");
    const auto d = decode_rpdo(frame("201#0F000CFE"), 0x201, rpdo_single());
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.controlword[0], 0x000F);
    EXPECT_EQ(d.value.target_torque[0], -500);
    EXPECT_EQ(decode_rpdo(frame("201#0F000C"), 0x201, rpdo_single()).error, DecodeError::wrong_dlc);
}

TEST(Pdo, DualChannelRpdoWithSharedControlword) {
    PdoMap m;
    m.count = 3;
    m.entry[0] = {{0x6040, 0}, Signal::controlword, 3};
    m.entry[1] = {{0x6071, 2}, Signal::target_torque, 1};  // right = :02
    m.entry[2] = {{0x6071, 1}, Signal::target_torque, 2};  // left = :01
    RpdoValues v;
    v.controlword[0] = v.controlword[1] = 0x000F;
    v.target_torque[0] = 1000;   // 0x03E8
    v.target_torque[1] = -1000;  // 0xFC18
    EXPECT_EQ(str(encode_rpdo(0x201, m, v)), "201#0F00E80318FC");
}

TEST(Pdo, TpdoPositionVelocity) {
    const auto d = decode_tpdo(frame("181#F0FFFF7F00F8FFFF"), 0x181, tpdo_pos_vel());
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.has_position, 1);
    EXPECT_EQ(d.value.has_velocity, 1);
    EXPECT_EQ(d.value.has_statusword, 0);
    EXPECT_EQ(d.value.position[0], 0x7FFFFFF0);
    EXPECT_EQ(d.value.velocity[0], -2048);
}

TEST(Pdo, TpdoStatuswordTorque) {
    const auto d = decode_tpdo(frame("281#37060CFE"), 0x281, tpdo_sw_torque());
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.statusword[0], 0x0637);
    EXPECT_EQ(d.value.torque[0], -500);
    TpdoValues v;
    v.statusword[0] = 0x0237;
    v.torque[0] = 250;
    EXPECT_EQ(str(encode_tpdo(0x281, tpdo_sw_torque(), v)), "281#3702FA00");
}

TEST(Pdo, TpdoRejectsWrongIdDlcAndImpossibleStatusword) {
    EXPECT_EQ(decode_tpdo(frame("182#37060CFE"), 0x281, tpdo_sw_torque()).error, DecodeError::wrong_id);
    EXPECT_EQ(decode_tpdo(frame("281#37060C"), 0x281, tpdo_sw_torque()).error, DecodeError::wrong_dlc);
    EXPECT_EQ(decode_tpdo(frame("281#37060CFE00"), 0x281, tpdo_sw_torque()).error, DecodeError::wrong_dlc);
    EXPECT_EQ(decode_tpdo(frame("281#01000000"), 0x281, tpdo_sw_torque()).error, DecodeError::bad_value);
    EXPECT_EQ(decode_tpdo(frame("281#R"), 0x281, tpdo_sw_torque()).error, DecodeError::wrong_id);
    const auto bad = decode_tpdo(frame("281#01000000"), 0x281, tpdo_sw_torque());
    EXPECT_EQ(bad.value.has_torque, 0);  // refused: no value escapes
    EXPECT_EQ(bad.value.torque[0], 0);
}

}  // namespace
}  // namespace ddmr::cia402
