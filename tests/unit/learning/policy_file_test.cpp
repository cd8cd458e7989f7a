#include "hac/learning/policy_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

namespace hac::learning {
namespace {

namespace fs = std::filesystem;

class PolicyFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("hac_policy_file_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static BidPolicy trained_policy() {
    PolicyConfig c;
    c.gru_hidden = 5;
    c.mlp_hidden = 7;
    c.mlp_layers = 3;
    c.state_scales.distance = 123.0;
    c.zero_output_init = false;
    auto policy = BidPolicy::create(c, 42);
    EXPECT_TRUE(policy);
    return std::move(*policy);
  }
  static std::vector<std::byte> image_of(const BidPolicy& p) {
    return encode_policy(p.config(),
                         std::span<const double>(p.parameters().data(),
                                                 static_cast<std::size_t>(p.parameters().size())));
  }
  void write(const fs::path& path, const std::vector<std::byte>& bytes) const {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  }
  /// Recomputes the trailing CRC so a deliberately wrong field passes the checksum.
  static void reseal(std::vector<std::byte>& bytes) {
    const std::uint32_t crc = crc32(std::span<const std::byte>(bytes).first(bytes.size() - 4));
    for (int k = 0; k < 4; ++k)
      bytes[bytes.size() - 4 + k] = static_cast<std::byte>((crc >> (8 * k)) & 0xFF);
  }

  fs::path dir_;
};

TEST(Crc32, MatchesTheStandardCheckValue) {
  const char text[] = "123456789";
  EXPECT_EQ(crc32(std::as_bytes(std::span<const char>(text, 9))), 0xCBF43926U);
  EXPECT_EQ(crc32({}), 0U);
  // Chaining equals one pass.
  const auto all = std::as_bytes(std::span<const char>(text, 9));
  EXPECT_EQ(crc32(all.subspan(4), crc32(all.first(4))), 0xCBF43926U);
}

TEST_F(PolicyFile, RoundTripKeepsConfigParametersAndOutputs) {
  const BidPolicy policy = trained_policy();
  const fs::path path = dir_ / "policy.bin";
  ASSERT_TRUE(save_policy(policy, path));
  EXPECT_FALSE(fs::exists(dir_ / "policy.bin.tmp"));
  EXPECT_EQ(fs::file_size(path), 132U + 8U * policy.parameter_count() + 4U);
  auto loaded = load_policy(path);
  ASSERT_TRUE(loaded) << loaded.error().message;
  EXPECT_EQ(loaded->parameters(), policy.parameters());
  EXPECT_EQ(loaded->config().gru_hidden, 5);
  EXPECT_EQ(loaded->config().mlp_layers, 3);
  EXPECT_EQ(loaded->config().state_scales.distance, 123.0);
  EXPECT_FALSE(loaded->config().zero_output_init);
  OutcomeMemory m = loaded->initial_memory();
  loaded->update_memory(m, TaskOutcome{1.3, 0.4, true});
  const StateVector s = BidState{10, 1, 0.5, 1, 0.7, 3}.as_vector();
  EXPECT_EQ(loaded->evaluate(s, m).mean, policy.evaluate(s, m).mean);
}

TEST_F(PolicyFile, MissingFileIsAnIoError) {
  auto loaded = load_policy(dir_ / "nope.bin");
  ASSERT_FALSE(loaded);
  EXPECT_EQ(loaded.error().code, ErrorCode::io_error);
  EXPECT_NE(loaded.error().message.find("nope.bin: cannot open"), std::string::npos);
}

TEST_F(PolicyFile, FlippedParameterByteIsAChecksumMismatch) {
  std::vector<std::byte> bytes = image_of(trained_policy());
  bytes[200] ^= std::byte{0x10};
  const fs::path path = dir_ / "policy.bin";
  write(path, bytes);
  auto loaded = load_policy(path);
  ASSERT_FALSE(loaded);
  EXPECT_EQ(loaded.error().code, ErrorCode::checksum_mismatch);
  EXPECT_EQ(loaded.error().message.rfind(path.string() + ": checksum mismatch", 0), 0U)
      << loaded.error().message;
}

TEST_F(PolicyFile, WrongVersionIsNamed) {
  std::vector<std::byte> bytes = image_of(trained_policy());
  bytes[8] = std::byte{3};
  auto loaded = decode_policy(bytes, "policy.bin");
  ASSERT_FALSE(loaded);
  EXPECT_EQ(loaded.error().code, ErrorCode::unsupported_version);
  EXPECT_EQ(loaded.error().message, "policy.bin: unsupported version 3 (this build reads 1)");
}

TEST_F(PolicyFile, BadMagicIsNotAPolicyFile) {
  std::vector<std::byte> bytes = image_of(trained_policy());
  bytes[0] = std::byte{'X'};
  auto loaded = decode_policy(bytes, "weights.bin");
  ASSERT_FALSE(loaded);
  EXPECT_EQ(loaded.error().code, ErrorCode::bad_magic);
  EXPECT_EQ(loaded.error().message, "weights.bin: not a hacfrl policy file (bad magic)");
  // A text file, too.
  const std::string text = "{\"weights\": []}\n";
  auto json = decode_policy(std::as_bytes(std::span<const char>(text)), "w.json");
  ASSERT_FALSE(json);
  EXPECT_EQ(json.error().code, ErrorCode::bad_magic);
}

TEST_F(PolicyFile, TruncatedAndPaddedFiles) {
  const std::vector<std::byte> bytes = image_of(trained_policy());
  for (std::size_t keep : {std::size_t{0}, std::size_t{5}, std::size_t{100}, bytes.size() - 1}) {
    auto loaded = decode_policy(std::span<const std::byte>(bytes).first(keep), "policy.bin");
    ASSERT_FALSE(loaded) << keep;
    EXPECT_EQ(loaded.error().code, ErrorCode::truncated) << keep;
    EXPECT_NE(loaded.error().message.find("truncated"), std::string::npos)
        << loaded.error().message;
  }
  std::vector<std::byte> padded = bytes;
  padded.push_back(std::byte{0});
  auto loaded = decode_policy(padded, "policy.bin");
  ASSERT_FALSE(loaded);
  EXPECT_EQ(loaded.error().code, ErrorCode::truncated);
  EXPECT_NE(loaded.error().message.find("trailing bytes"), std::string::npos);
}

TEST_F(PolicyFile, ParameterCountThatDoesNotFitTheConfig) {
  PolicyConfig c;  // 1347 parameters
  const std::vector<double> too_few(120, 0.25);
  const std::vector<std::byte> bytes = encode_policy(c, too_few);  // consistent CRC, wrong count
  auto loaded = decode_policy(bytes, "policy.bin");
  ASSERT_FALSE(loaded);
  EXPECT_EQ(loaded.error().code, ErrorCode::parameter_count_mismatch);
  EXPECT_EQ(loaded.error().message,
            "policy.bin: parameter count 120 does not match config (expected 1347)");
}

TEST_F(PolicyFile, InvalidStoredConfigIsNamed) {
  std::vector<std::byte> bytes = image_of(trained_policy());
  bytes[12] = std::byte{99};  // gru_hidden = 99 > 32
  reseal(bytes);
  auto loaded = decode_policy(bytes, "policy.bin");
  ASSERT_FALSE(loaded);
  EXPECT_EQ(loaded.error().code, ErrorCode::invalid_config);
  EXPECT_NE(loaded.error().message.find("policy.bin: policy config: gru_hidden = 99"),
            std::string::npos)
      << loaded.error().message;
}

TEST_F(PolicyFile, NonFiniteParameterIsRejected) {
  std::vector<std::byte> bytes = image_of(trained_policy());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::memcpy(bytes.data() + 132 + 8 * 3, &nan, 8);  // parameter 3 (little-endian host)
  reseal(bytes);
  auto loaded = decode_policy(bytes, "policy.bin");
  ASSERT_FALSE(loaded);
  EXPECT_EQ(loaded.error().code, ErrorCode::non_finite_parameter);
  EXPECT_EQ(loaded.error().message, "policy.bin: parameter 3 is not finite");
}

TEST_F(PolicyFile, SaveIntoMissingDirectoryFailsCleanly) {
  auto saved = save_policy(trained_policy(), dir_ / "no" / "such" / "dir" / "p.bin");
  ASSERT_FALSE(saved);
  EXPECT_EQ(saved.error().code, ErrorCode::io_error);
  EXPECT_NE(saved.error().message.find("p.bin"), std::string::npos);
}

}  // namespace
}  // namespace hac::learning
