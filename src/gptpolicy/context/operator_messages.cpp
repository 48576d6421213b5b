#include "gptpolicy/context/operator_messages.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace gptpolicy::context {
namespace {

bool continuation(unsigned char c) { return (c & 0xC0) == 0x80; }

// Length of the valid UTF-8 sequence at text[i], 0 when it is not one (RFC 3629 ranges).
std::size_t utf8_length(const std::string& text, std::size_t i) {
  const auto at = [&](std::size_t k) { return static_cast<unsigned char>(text[i + k]); };
  const unsigned char c = at(0);
  const std::size_t left = text.size() - i;
  if (c >= 0xC2 && c <= 0xDF) return left >= 2 && continuation(at(1)) ? 2 : 0;
  if (c >= 0xE0 && c <= 0xEF) {
    if (left < 3 || !continuation(at(1)) || !continuation(at(2))) return 0;
    if (c == 0xE0 && at(1) < 0xA0) return 0;  // overlong
    if (c == 0xED && at(1) > 0x9F) return 0;  // surrogates
    return 3;
  }
  if (c >= 0xF0 && c <= 0xF4) {
    if (left < 4 || !continuation(at(1)) || !continuation(at(2)) || !continuation(at(3))) return 0;
    if (c == 0xF0 && at(1) < 0x90) return 0;
    if (c == 0xF4 && at(1) > 0x8F) return 0;
    return 4;
  }
  return 0;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

std::string clean_message_text(const std::string& raw) {
  std::string out;
  out.reserve(raw.size());
  for (std::size_t i = 0; i < raw.size();) {
    const auto c = static_cast<unsigned char>(raw[i]);
    if (c < 0x80) {
      if (c >= 0x20 && c != 0x7F)
        out.push_back(static_cast<char>(c));
      else if (c == '\t')
        out.push_back(' ');
      ++i;
      continue;
    }
    const std::size_t n = utf8_length(raw, i);
    if (n == 0) {
      out += "\xEF\xBF\xBD";
      ++i;
    } else {
      out.append(raw, i, n);
      i += n;
    }
  }
  const auto first = out.find_first_not_of(' ');
  if (first == std::string::npos) return "";
  return out.substr(first, out.find_last_not_of(' ') - first + 1);
}

void FileOperatorChannel::check_path(const std::filesystem::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw OperatorChannelError(path.string() + ": " + std::strerror(errno));
  if (!S_ISREG(st.st_mode) && !S_ISFIFO(st.st_mode))
    throw OperatorChannelError(path.string() + ": not a regular file or a FIFO");
  if (::access(path.c_str(), R_OK) != 0)
    throw OperatorChannelError(path.string() + ": not readable: " + std::strerror(errno));
}

FileOperatorChannel::FileOperatorChannel(const std::filesystem::path& path, std::string source,
                                         std::size_t max_line_bytes)
    : path_(path),
      source_(std::move(source)),
      max_line_(max_line_bytes == 0 ? 1 : max_line_bytes),
      start_(std::chrono::steady_clock::now()) {
  check_path(path);
  // O_NONBLOCK: a FIFO opens at once without a writer, and reads never wait for one.
  fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) throw OperatorChannelError(path.string() + ": " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || (!S_ISREG(st.st_mode) && !S_ISFIFO(st.st_mode))) {
    ::close(fd_);
    throw OperatorChannelError(path.string() + ": not a regular file or a FIFO");
  }
  fifo_ = S_ISFIFO(st.st_mode);
}

FileOperatorChannel::~FileOperatorChannel() {
  if (fd_ >= 0) ::close(fd_);
}

void FileOperatorChannel::emit(std::vector<OperatorMessage>& out, std::string line, bool cut) {
  std::string text = clean_message_text(line);
  if (text.empty()) return;
  if (cut) text += " [message cut at " + std::to_string(max_line_) + " bytes]";
  out.push_back({source_, std::move(text), seconds_since(start_)});
}

std::vector<OperatorMessage> FileOperatorChannel::poll() {
  std::size_t budget = kMaxBytesPerPoll;
  char buf[4096];
  while (budget > 0 && backlog_.size() < kMaxMessagesPerPoll) {
    if (!fifo_) {
      // A file rewritten shorter than what was read starts over from its beginning.
      struct stat st {};
      const off_t at = ::lseek(fd_, 0, SEEK_CUR);
      if (::fstat(fd_, &st) == 0 && at > st.st_size) {
        ::lseek(fd_, 0, SEEK_SET);
        pending_.clear();
        dropping_ = false;
      }
    }
    const ssize_t n = ::read(fd_, buf, std::min(sizeof buf, budget));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;  // EAGAIN: a writer is there but has sent nothing more
    if (n == 0) {
      // A FIFO without writers: the last writer's unfinished line is complete.
      if (fifo_ && !pending_.empty() && !dropping_) emit(backlog_, pending_, false);
      if (fifo_) pending_.clear(), dropping_ = false;
      break;
    }
    budget -= static_cast<std::size_t>(n);
    for (ssize_t i = 0; i < n; ++i) {
      const char ch = buf[i];
      if (ch == '\n') {
        if (!dropping_) emit(backlog_, pending_, false);
        pending_.clear();
        dropping_ = false;
      } else if (dropping_) {
        continue;
      } else if (pending_.size() >= max_line_) {
        emit(backlog_, pending_, true);
        pending_.clear();
        dropping_ = true;
      } else {
        pending_.push_back(ch);
      }
    }
  }
  const std::size_t take = std::min(backlog_.size(), kMaxMessagesPerPoll);
  std::vector<OperatorMessage> out(std::make_move_iterator(backlog_.begin()),
                                   std::make_move_iterator(backlog_.begin() + take));
  backlog_.erase(backlog_.begin(), backlog_.begin() + take);
  return out;
}

void QueueOperatorChannel::push(OperatorMessage message) {
  message.text = clean_message_text(message.text);
  if (message.text.empty()) return;
  std::lock_guard lock(mutex_);
  queue_.push_back(std::move(message));
}

std::vector<OperatorMessage> QueueOperatorChannel::poll() {
  std::lock_guard lock(mutex_);
  std::vector<OperatorMessage> out;
  out.swap(queue_);
  return out;
}

void CombinedOperatorChannel::add(OperatorChannel* channel) {
  if (channel) channels_.push_back(channel);
}

std::vector<OperatorMessage> CombinedOperatorChannel::poll() {
  std::vector<OperatorMessage> out;
  for (auto* c : channels_)
    for (auto& m : c->poll()) out.push_back(std::move(m));
  return out;
}

}  // namespace gptpolicy::context
