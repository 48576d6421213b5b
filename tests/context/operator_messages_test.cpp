// Operator message channels: a regular file read as it grows, a real FIFO with writers coming
// and going, bounded lines, clean text, and several channels as one.
#include "gptpolicy/context/operator_messages.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>

#include "../support/temp_dir.hpp"

namespace gptpolicy::context {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> texts(const std::vector<OperatorMessage>& ms) {
  std::vector<std::string> out;
  for (const auto& m : ms) out.push_back(m.text);
  return out;
}

void write_all(int fd, const std::string& s) {
  ASSERT_EQ(::write(fd, s.data(), s.size()), static_cast<ssize_t>(s.size()));
}

TEST(FileOperatorChannel, AFileIsReadAsItGrowsOneMessagePerCompleteLine) {
  const auto dir = test::fresh_temp_dir("opmsg_file");
  fs::create_directories(dir);
  const auto path = dir / "messages.txt";
  std::ofstream(path) << "already there\n\n   \n";
  FileOperatorChannel ch(path);
  EXPECT_FALSE(ch.is_fifo());
  const auto first = ch.poll();
  ASSERT_EQ(texts(first), std::vector<std::string>{"already there"});
  EXPECT_EQ(first[0].source, "operator");
  EXPECT_TRUE(ch.poll().empty());
  {
    std::ofstream out(path, std::ios::app);
    out << "move the red block first\nhalf a li";
  }
  EXPECT_EQ(texts(ch.poll()), std::vector<std::string>{"move the red block first"});
  // The unfinished line waits for its newline (the writer may be in the middle of it).
  EXPECT_TRUE(ch.poll().empty());
  std::ofstream(path, std::ios::app) << "ne\r\n";
  EXPECT_EQ(texts(ch.poll()), std::vector<std::string>{"half a line"});
  fs::remove_all(dir);
}

TEST(FileOperatorChannel, ALongLineIsCutAndMarkedAndTheNextLineFollows) {
  const auto dir = test::fresh_temp_dir("opmsg_long");
  fs::create_directories(dir);
  const auto path = dir / "m.txt";
  std::ofstream(path) << std::string(100, 'a') << "\nnext\n";
  FileOperatorChannel ch(path, "operator", 10);
  const auto got = texts(ch.poll());
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], std::string(10, 'a') + " [message cut at 10 bytes]");
  EXPECT_EQ(got[1], "next");
  fs::remove_all(dir);
}

TEST(FileOperatorChannel, APollTakesAtMostItsShareAndTheRestWaits) {
  const auto dir = test::fresh_temp_dir("opmsg_many");
  fs::create_directories(dir);
  const auto path = dir / "m.txt";
  {
    std::ofstream out(path);
    for (int i = 0; i < 40; ++i) out << "m" << i << "\n";
  }
  FileOperatorChannel ch(path);
  std::vector<std::string> all;
  for (int poll = 0; poll < 10; ++poll) {
    const auto got = texts(ch.poll());
    EXPECT_LE(got.size(), FileOperatorChannel::kMaxMessagesPerPoll);
    all.insert(all.end(), got.begin(), got.end());
  }
  ASSERT_EQ(all.size(), 40u);
  for (int i = 0; i < 40; ++i) EXPECT_EQ(all[i], "m" + std::to_string(i));
  fs::remove_all(dir);
}

TEST(FileOperatorChannel, AFifoNeedsNoWriterAndToleratesWritersComingAndGoing) {
  const auto dir = test::fresh_temp_dir("opmsg_fifo");
  fs::create_directories(dir);
  const auto path = dir / "fifo";
  ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
  FileOperatorChannel ch(path, "operator");  // opens at once: no writer yet
  EXPECT_TRUE(ch.is_fifo());
  EXPECT_TRUE(ch.poll().empty());

  int w = ::open(path.c_str(), O_WRONLY | O_NONBLOCK);
  ASSERT_GE(w, 0);
  write_all(w, "stop after this block\npart");
  EXPECT_EQ(texts(ch.poll()), std::vector<std::string>{"stop after this block"});
  EXPECT_TRUE(ch.poll().empty());  // the writer is still there, mid-line
  write_all(w, "ial\n");
  EXPECT_EQ(texts(ch.poll()), std::vector<std::string>{"partial"});
  ::close(w);
  EXPECT_TRUE(ch.poll().empty());

  // A second writer after the first left; its unterminated last line counts when it leaves.
  w = ::open(path.c_str(), O_WRONLY | O_NONBLOCK);
  ASSERT_GE(w, 0);
  write_all(w, "second writer\nno newline");
  ::close(w);
  EXPECT_EQ(texts(ch.poll()), (std::vector<std::string>{"second writer", "no newline"}));
  EXPECT_TRUE(ch.poll().empty());
  fs::remove_all(dir);
}

TEST(FileOperatorChannel, APathThatIsNeitherFileNorFifoIsRefusedNamingIt) {
  const auto dir = test::fresh_temp_dir("opmsg_bad");
  fs::create_directories(dir);
  try {
    FileOperatorChannel ch(dir);
    ADD_FAILURE() << "a directory was accepted";
  } catch (const OperatorChannelError& e) {
    EXPECT_NE(std::string(e.what()).find(dir.string()), std::string::npos) << e.what();
  }
  EXPECT_THROW(FileOperatorChannel::check_path(dir / "missing"), OperatorChannelError);
  fs::remove_all(dir);
}

TEST(CleanMessageText, InvalidUtf8AndControlCharactersNeverReachTheRecord) {
  EXPECT_EQ(clean_message_text("  hi\tthere\x01\x7f  "), "hi there");
  EXPECT_EQ(clean_message_text("caf\xc3\xa9"), "caf\xc3\xa9");
  EXPECT_EQ(clean_message_text("bad \xff\xc3 end"), "bad \xEF\xBF\xBD\xEF\xBF\xBD end");
  EXPECT_EQ(clean_message_text("\xed\xa0\x80"),
            "\xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD");  // surrogate
  EXPECT_EQ(clean_message_text(" \r\n "), "");
}

TEST(QueueAndCombinedChannels, CollectInOrderAndDropBlankMessages) {
  QueueOperatorChannel a, b;
  CombinedOperatorChannel all;
  EXPECT_TRUE(all.empty());
  all.add(&a);
  all.add(&b);
  all.add(nullptr);
  b.push({"simulated_human", "points at the lemon", 1.0});
  a.push({"terminal", "go", 2.0});
  a.push({"terminal", "   ", 3.0});
  const auto got = all.poll();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].source, "terminal");
  EXPECT_EQ(got[1].text, "points at the lemon");
  EXPECT_TRUE(all.poll().empty());
}

}  // namespace
}  // namespace gptpolicy::context
