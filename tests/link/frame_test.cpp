#include "engine/link/frame.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <vector>

namespace armlab::link {
namespace {

std::vector<std::uint8_t> Bytes(std::initializer_list<int> v) {
  std::vector<std::uint8_t> out;
  for (int b : v) out.push_back(static_cast<std::uint8_t>(b));
  return out;
}

TEST(Frame, VendorTestVectors) {
  std::uint8_t buf[16];
  ASSERT_EQ(EncodeRequest(kCmdReadPositions, 0, buf, sizeof(buf)), 6u);
  EXPECT_EQ(std::vector<std::uint8_t>(buf, buf + 6), Bytes({0xFD, 0xDF, 0x02, 0x41, 0x00, 0xBC}));
  ASSERT_EQ(EncodeRequest(kCmdStatus, 0, buf, sizeof(buf)), 6u);
  EXPECT_EQ(std::vector<std::uint8_t>(buf, buf + 6), Bytes({0xFD, 0xDF, 0x02, 0x52, 0x00, 0xAB}));
  const auto v = Bytes({0xFD, 0xDF, 0x02, 0x41, 0x00, 0xBC});
  EXPECT_EQ(Checksum(v.data(), v.size()), 0xBC);
}

TEST(Frame, MoveAllLayoutAndRoundTrip) {
  std::array<std::int16_t, kSlots> t{};
  for (int i = 0; i < kSlots; ++i) t[i] = static_cast<std::int16_t>(i * 1000 - 15000);
  t[0] = kSlotKeep;
  std::array<std::uint8_t, kMaxFrame> buf{};
  const std::size_t n = EncodeMoveAll(t, 2, buf.data(), buf.size());
  ASSERT_EQ(n, 68u);
  EXPECT_EQ(buf[2], 64);  // LEN = total - 4
  EXPECT_EQ(buf[3], kCmdMoveAll);
  EXPECT_EQ(buf[5], 0x7F);  // big endian
  EXPECT_EQ(buf[6], 0xFF);
  FrameParser p(FrameParser::Side::kCommands);
  p.Push(buf.data(), n);
  Frame f;
  ASSERT_TRUE(p.Next(&f));
  EXPECT_EQ(f.cmd, kCmdMoveAll);
  ASSERT_EQ(f.WordCount(), kSlots + 1);
  for (int i = 0; i < kSlots; ++i) EXPECT_EQ(static_cast<std::int16_t>(f.Word(i)), t[i]);
  EXPECT_EQ(f.Word(kSlots), 2);
  EXPECT_FALSE(p.Next(&f));
  EXPECT_EQ(EncodeMoveAll(t, 2, buf.data(), 67), 0u);  // does not fit
}

TEST(Frame, ParserResynchronisesOnGarbageAndTruncation) {
  std::array<std::uint8_t, kMaxFrame> good{};
  std::array<std::uint16_t, kSlots + 1> w{};
  for (int i = 0; i <= kSlots; ++i) w[i] = static_cast<std::uint16_t>(0xFD00 + i);  // FD bytes
  const std::size_t n =
      EncodeWords(kCmdReadPositions, 0, w.data(), kSlots + 1, good.data(), good.size());
  ASSERT_EQ(n, 68u);
  std::vector<std::uint8_t> stream = Bytes({0x00, 0xFD, 0x13, 0xFD, 0xDF, 0x02});  // garbage
  stream.insert(stream.end(), good.begin(), good.begin() + 30);  // truncated frame
  stream.insert(stream.end(), good.begin(), good.begin() + n);   // complete frame
  std::vector<std::uint8_t> bad(good.begin(), good.begin() + n);
  bad[n - 1] ^= 1;  // checksum error
  stream.insert(stream.end(), bad.begin(), bad.end());
  stream.insert(stream.end(), good.begin(), good.begin() + n);
  FrameParser p(FrameParser::Side::kReplies);
  Frame f;
  int frames = 0;
  for (std::uint8_t b : stream) {  // byte by byte, as a slow port delivers them
    p.Push(&b, 1);
    while (p.Next(&f)) {
      ++frames;
      EXPECT_EQ(f.cmd, kCmdReadPositions);
      EXPECT_EQ(f.Word(3), 0xFD03);
    }
  }
  EXPECT_EQ(frames, 2);
  EXPECT_GT(p.rejected(), 0u);
  EXPECT_GT(p.garbage_bytes(), 0u);
}

TEST(Frame, RejectsWrongLengthAndUnknownCommand) {
  std::uint8_t buf[16];
  // A 0x41 reply must be 68 bytes: a 6-byte one is the request, not a reply.
  EncodeRequest(kCmdReadPositions, 0, buf, sizeof(buf));
  FrameParser replies(FrameParser::Side::kReplies);
  replies.Push(buf, 6);
  Frame f;
  EXPECT_FALSE(replies.Next(&f));
  EXPECT_EQ(replies.last_error(), ParseError::kBadLength);
  EncodeRequest(0x99, 0, buf, sizeof(buf));
  FrameParser commands(FrameParser::Side::kCommands);
  commands.Push(buf, 6);
  EXPECT_FALSE(commands.Next(&f));
  EXPECT_EQ(commands.last_error(), ParseError::kUnknownCommand);
}

// Seeded randomized fuzzing of the parser: 10^7 frames, half random bytes of random length,
// half valid frames with random bit flips, fed in random chunk sizes. Every frame that comes
// out must be verified (known command, its length, its checksum). The frame stream is built
// once per batch so the loop is dominated by the parser. Under ASan/UBSan every buffer access
// of the parser is checked; the count stays 10^7 there too.
TEST(FrameFuzz, TenMillionRandomAndBitFlippedFrames) {
  std::uint64_t s = 0x5EEDF00Dull;
  const auto next = [&s]() {  // xorshift64*
    s ^= s >> 12;
    s ^= s << 25;
    s ^= s >> 27;
    return s * 2685821657736338717ull;
  };
  const std::uint8_t cmds[] = {kCmdMoveAll,
                               kCmdServo,
                               kCmdReadPositions,
                               kCmdReadCurrents,
                               kCmdReadTempVolt,
                               kCmdVersion,
                               kCmdStatus,
                               0x01,
                               0x99};
  constexpr std::size_t kFrames = 10'000'000;
  constexpr std::size_t kBatch = 4096;
  FrameParser replies(FrameParser::Side::kReplies);
  FrameParser commands(FrameParser::Side::kCommands);
  std::vector<std::uint8_t> stream;
  stream.reserve(kBatch * 80);
  std::array<std::uint8_t, kMaxFrame> frame{};
  std::array<std::uint8_t, kMaxPayload> data{};
  Frame f;
  std::uint64_t out_frames = 0, clean_frames = 0;
  for (std::size_t done = 0; done < kFrames; done += kBatch) {
    stream.clear();
    for (std::size_t k = 0; k < kBatch; ++k) {
      const std::uint64_t r = next();
      if (r & 1) {  // random bytes, sometimes starting with a header
        const std::size_t len = (r >> 8) % 80;
        const std::size_t at = stream.size();
        for (std::size_t i = 0; i < len; i += 8) {
          const std::uint64_t v = next();
          for (std::size_t b = 0; b < 8 && i + b < len; ++b)
            stream.push_back(static_cast<std::uint8_t>(v >> (8 * b)));
        }
        if (len >= 4 && ((r >> 20) & 1)) {
          stream[at] = kHeader0;
          stream[at + 1] = kHeader1;
        }
      } else {  // a valid frame, maybe with bit flips
        const std::uint8_t cmd = cmds[(r >> 8) % sizeof(cmds)];
        std::size_t len = ReplyLength(cmd);
        if (len == 0 || ((r >> 16) & 3) == 0) len = 6 + (r >> 24) % 70;
        const std::size_t payload = len - 6;
        for (std::size_t i = 0; i < payload; ++i) data[i] = static_cast<std::uint8_t>(next());
        const std::size_t n = EncodeFrame(cmd, 0, data.data(), payload, frame.data(), frame.size());
        const int flips = static_cast<int>((r >> 40) % 4);
        for (int i = 0; i < flips; ++i) {
          const std::uint64_t b = next();
          frame[b % n] ^= static_cast<std::uint8_t>(1u << ((b >> 32) % 8));
        }
        if (flips == 0 && ReplyLength(cmd) == n) ++clean_frames;
        stream.insert(stream.end(), frame.begin(), frame.begin() + n);
      }
    }
    // Feed in random chunks to both parsers.
    std::size_t pos = 0;
    while (pos < stream.size()) {
      const std::size_t chunk = std::min<std::size_t>(1 + next() % 300, stream.size() - pos);
      replies.Push(stream.data() + pos, chunk);
      commands.Push(stream.data() + pos, chunk);
      pos += chunk;
      while (replies.Next(&f)) {
        ++out_frames;
        ASSERT_EQ(f.TotalLength(), ReplyLength(f.cmd));
      }
      while (commands.Next(&f)) ASSERT_EQ(f.TotalLength(), CommandLength(f.cmd));
    }
  }
  // Random garbage may hide a few clean frames (a false header swallowing them); most must
  // come through.
  EXPECT_GT(out_frames, clean_frames * 9 / 10);
  EXPECT_GT(replies.rejected(), 0u);
  EXPECT_GT(replies.garbage_bytes(), 0u);
}

}  // namespace
}  // namespace armlab::link
