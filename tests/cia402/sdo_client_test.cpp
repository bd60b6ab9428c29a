// The steppable SDO client: request, response, abort, timeout with retries, stray frames.
#include <gtest/gtest.h>

#include "ddmr/cia402/sdo_client.hpp"
#include "test_support.hpp"

namespace ddmr::cia402 {
namespace {

using test::frame;
using test::str;
constexpr std::int64_t kMs = 1'000'000;

SdoClient client() {
    SdoClient c;
    c.configure(100 * kMs, 2);
    return c;
}

TEST(SdoClient, DownloadAnswered) {
    SdoClient c = client();
    EXPECT_EQ(str(c.begin_download(1, 0x6060, 0, 3, 1, 0)), "601#2F60600003000000");
    EXPECT_TRUE(c.busy());
    CanFrame out;
    EXPECT_FALSE(c.poll(50 * kMs, out));
    EXPECT_TRUE(c.on_frame(frame("581#6060600000000000")));
    EXPECT_EQ(c.status(), SdoClient::Status::done);
    EXPECT_EQ(c.attempts(), 1);
}

TEST(SdoClient, UploadAnsweredWithValue) {
    SdoClient c = client();
    EXPECT_EQ(str(c.begin_upload(1, 0x6076, 0, 4, 0)), "601#4076600000000000");
    EXPECT_TRUE(c.on_frame(frame("581#43766000D0070000")));
    EXPECT_EQ(c.status(), SdoClient::Status::done);
    EXPECT_EQ(c.value(), 2000u);
    EXPECT_EQ(c.value_size(), 4);
}

TEST(SdoClient, AbortEndsTheTransferWithItsCodeAndNoRetry) {
    SdoClient c = client();
    c.begin_download(2, 0x6060, 0, 10, 1, 0);
    EXPECT_TRUE(c.on_frame(frame("582#8060600030000906")));
    EXPECT_EQ(c.status(), SdoClient::Status::aborted);
    EXPECT_EQ(c.abort_code(), 0x06090030u);
    EXPECT_FALSE(c.local_abort());
    CanFrame out;
    EXPECT_FALSE(c.poll(1000 * kMs, out));
}

TEST(SdoClient, TimeoutRetriesThenSendsAbort) {
    SdoClient c = client();
    c.begin_download(1, 0x1017, 0, 100, 2, 0);
    CanFrame out;
    EXPECT_FALSE(c.poll(99 * kMs, out));
    ASSERT_TRUE(c.poll(100 * kMs, out));
    EXPECT_EQ(str(out), "601#2B17100064000000");  // retry 1
    EXPECT_TRUE(c.busy());
    ASSERT_TRUE(c.poll(200 * kMs, out));
    EXPECT_EQ(str(out), "601#2B17100064000000");  // retry 2
    EXPECT_EQ(c.attempts(), 3);
    ASSERT_TRUE(c.poll(300 * kMs, out));
    EXPECT_EQ(str(out), "601#8017100000000405");  // abort 0x05040000 to the server
    EXPECT_EQ(c.status(), SdoClient::Status::timed_out);
    EXPECT_EQ(c.abort_code(), 0x05040000u);
}

TEST(SdoClient, LateResponseToAnEarlierAttemptStillCompletes) {
    SdoClient c = client();
    c.begin_download(1, 0x1017, 0, 100, 2, 0);
    CanFrame out;
    ASSERT_TRUE(c.poll(100 * kMs, out));
    EXPECT_TRUE(c.on_frame(frame("581#6017100000000000")));
    EXPECT_EQ(c.status(), SdoClient::Status::done);
}

TEST(SdoClient, IgnoresOtherNodesOtherObjectsAndWrongKinds) {
    SdoClient c = client();
    c.begin_upload(1, 0x6041, 0, 2, 0);
    EXPECT_FALSE(c.on_frame(frame("582#4B41600037020000")));  // node 2
    EXPECT_FALSE(c.on_frame(frame("581#4B40600037020000")));  // 0x6040, not ours
    EXPECT_FALSE(c.on_frame(frame("581#6041600000000000")));  // download response to an upload
    EXPECT_FALSE(c.on_frame(frame("181#4B41600037020000")));  // a TPDO
    EXPECT_TRUE(c.busy());
    EXPECT_TRUE(c.on_frame(frame("581#4B41600037020000")));
    EXPECT_EQ(c.value(), 0x0237u);
}

TEST(SdoClient, UploadOfUnexpectedSizeIsALocalAbort) {
    SdoClient c = client();
    c.begin_upload(1, 0x6041, 0, 2, 0);
    EXPECT_TRUE(c.on_frame(frame("581#4341600037020000")));  // 4 bytes for a u16
    EXPECT_EQ(c.status(), SdoClient::Status::aborted);
    EXPECT_EQ(c.abort_code(), 0x06070010u);
    EXPECT_TRUE(c.local_abort());
}

TEST(SdoClient, SegmentedUploadIsRefused) {
    SdoClient c = client();
    c.begin_upload(1, 0x1008, 0, 0, 0);
    EXPECT_TRUE(c.on_frame(frame("581#4108100010000000")));
    EXPECT_EQ(c.status(), SdoClient::Status::aborted);
    EXPECT_TRUE(c.local_abort());
}

}  // namespace
}  // namespace ddmr::cia402
