// SPDX-License-Identifier: BSD-3-Clause
// hal/secoc key_file (hosted): the key file's type, owner, mode and content checks, and the persisted
// boot epoch. Every file is created here, in a fresh temporary folder; no key comes from the repository.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <string>
#include <utility>

#include "svfc/hal/secoc/key_file.hpp"

namespace svfc::hal::secoc {
namespace {

class KeyFile : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* base = std::getenv("TMPDIR");
    std::string tmpl = std::string(base != nullptr && base[0] != '\0' ? base : "/tmp") + "/svfc_secoc_XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    const std::string cmd = "rm -rf '" + dir_ + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
  }
  // POSIX I/O rather than iostreams: GCC 12's -Wnull-dereference misfires on <streambuf> at -O3.
  std::string write(const std::string& name, const std::string& content, mode_t mode = 0600) {
    const std::string path = dir_ + "/" + name;
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    EXPECT_GE(fd, 0) << path;
    if (fd >= 0) {
      EXPECT_EQ(::write(fd, content.data(), content.size()), static_cast<ssize_t>(content.size()));
      ::close(fd);
    }
    EXPECT_EQ(::chmod(path.c_str(), mode), 0);
    return path;
  }
  static std::string read_text(const std::string& path) {
    std::string out;
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return out;
    char buf[256];
    for (ssize_t k; (k = ::read(fd, buf, sizeof buf)) > 0;) out.append(buf, static_cast<std::size_t>(k));
    ::close(fd);
    return out;
  }
  Status load(const std::string& path, Key& key, FileReport& r) { return load_key_file(path.c_str(), key, &r); }

  std::string dir_;
};

const std::string kRaw = std::string("\x2b\x7e\x15\x16\x28\xae\xd2\xa6\xab\xf7\x15\x88\x09\xcf\x4f\x3c", 16);
const Key kExpected = {0x2b, 0x7e, 0x15, 0x16, 0x28, 0xae, 0xd2, 0xa6, 0xab, 0xf7, 0x15, 0x88, 0x09, 0xcf, 0x4f, 0x3c};

TEST_F(KeyFile, AcceptsRawAndHexKeysWithOwnerOnlyModes) {
  Key key{};
  FileReport r;
  ASSERT_EQ(load(write("raw", kRaw), key, r), Status::ok) << r.message;
  EXPECT_EQ(key, kExpected);
  EXPECT_EQ(r.problem, FileProblem::none);
  key = {};
  ASSERT_EQ(load(write("hex", "2b7e151628aed2a6abf7158809cf4f3c"), key, r), Status::ok) << r.message;
  EXPECT_EQ(key, kExpected);
  key = {};
  ASSERT_EQ(load(write("hexnl", "2B7E151628AED2A6ABF7158809CF4F3C\n", 0400), key, r), Status::ok) << r.message;
  EXPECT_EQ(key, kExpected);
  if (::geteuid() == 0) {  // stricter than 0600 is fine (only root can still read these)
    ASSERT_EQ(load(write("w", kRaw, 0200), key, r), Status::ok) << r.message;
    ASSERT_EQ(load(write("none", kRaw, 0000), key, r), Status::ok) << r.message;
  }
}

TEST_F(KeyFile, RefusesPermissiveModes) {
  for (const mode_t mode :
       std::initializer_list<mode_t>{0644, 0640, 0604, 0660, 0606, 0700, 0610, 0601, 04600, 02600, 01600}) {
    Key key = kExpected;
    key[0] = 0;
    const Key before = key;
    FileReport r;
    char name[16];  // (not "k" + std::to_string(): GCC 12 -Wrestrict false positive at -O3)
    std::snprintf(name, sizeof name, "k%o", static_cast<unsigned>(mode));
    const std::string path = write(name, kRaw, mode);
    EXPECT_EQ(load(path, key, r), Status::permission_denied) << std::oct << mode;
    EXPECT_EQ(r.problem, FileProblem::too_permissive) << std::oct << mode;
    EXPECT_EQ(r.mode, static_cast<std::uint32_t>(mode));
    EXPECT_EQ(key, before);  // untouched on failure
    EXPECT_NE(std::string(r.message).find(path), std::string::npos) << r.message;
    EXPECT_NE(std::string(r.message).find("chmod 600"), std::string::npos) << r.message;
  }
}

TEST_F(KeyFile, RefusesAFileOfAnotherUser) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to create a file owned by another user";
  const std::string path = write("other", kRaw);
  ASSERT_EQ(::chown(path.c_str(), 65534, 65534), 0);
  Key key{};
  FileReport r;
  EXPECT_EQ(load(path, key, r), Status::permission_denied);
  EXPECT_EQ(r.problem, FileProblem::wrong_owner);
  EXPECT_EQ(r.uid, 65534u);
  EXPECT_NE(std::string(r.message).find("owned by uid 65534"), std::string::npos) << r.message;
}

TEST_F(KeyFile, RefusesWhatIsNotARegularFile) {
  Key key{};
  FileReport r;
  const std::string target = write("target", kRaw);
  const std::string link = dir_ + "/link";
  ASSERT_EQ(::symlink(target.c_str(), link.c_str()), 0);
  EXPECT_EQ(load(link, key, r), Status::invalid_argument);
  EXPECT_EQ(r.problem, FileProblem::symlink) << r.message;

  const std::string sub = dir_ + "/sub";
  ASSERT_EQ(::mkdir(sub.c_str(), 0700), 0);
  EXPECT_EQ(load(sub, key, r), Status::invalid_argument);
  EXPECT_EQ(r.problem, FileProblem::not_regular) << r.message;

  const std::string fifo = dir_ + "/fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(load(fifo, key, r), Status::invalid_argument);  // and does not block on the FIFO
  EXPECT_EQ(r.problem, FileProblem::not_regular) << r.message;

  EXPECT_EQ(load(dir_ + "/missing", key, r), Status::io_error);
  EXPECT_EQ(r.problem, FileProblem::cannot_open);
  EXPECT_NE(std::string(r.message).find("No such file"), std::string::npos) << r.message;
  EXPECT_EQ(load_key_file(nullptr, key, &r), Status::invalid_argument);
  EXPECT_EQ(load_key_file("", key, nullptr), Status::invalid_argument);
  EXPECT_EQ(key, Key{});
}

TEST(FileProblemNames, AreTheEnumeratorsSpellingsAndNeverNull) {
  // The header promises stable short names: each is the enumerator's own spelling as key_file.hpp declares it
  // (typed here from the declaration, in its order), and a value outside the enum still gets a string.
  const std::pair<FileProblem, const char*> kNames[] = {
      {FileProblem::none, "none"},
      {FileProblem::cannot_open, "cannot_open"},
      {FileProblem::symlink, "symlink"},
      {FileProblem::not_regular, "not_regular"},
      {FileProblem::wrong_owner, "wrong_owner"},
      {FileProblem::too_permissive, "too_permissive"},
      {FileProblem::bad_size, "bad_size"},
      {FileProblem::bad_content, "bad_content"},
      {FileProblem::weak_key, "weak_key"},
      {FileProblem::read_failed, "read_failed"},
      {FileProblem::write_failed, "write_failed"},
  };
  for (const auto& [problem, name] : kNames) {
    ASSERT_NE(to_string(problem), nullptr);
    EXPECT_STREQ(to_string(problem), name);
  }
  EXPECT_STREQ(to_string(static_cast<FileProblem>(200)), "unknown");
}

TEST_F(KeyFile, RefusesWrongSizesAndContent) {
  Key key{};
  FileReport r;
  for (const std::string& content :
       {std::string(), kRaw.substr(0, 15), kRaw + "x", std::string(31, 'a'), std::string(33, 'a'),
        std::string(32, 'a') + "\r\n", std::string(32, 'a') + "\n\n", std::string(64, 'a'), std::string(1000, 'a')}) {
    EXPECT_EQ(load(write("size", content), key, r), Status::bad_length) << content.size();
    EXPECT_EQ(r.problem, FileProblem::bad_size) << content.size();
  }
  EXPECT_EQ(load(write("nothex", "2b7e151628aed2a6abf7158809cf4f3g"), key, r), Status::bad_format);
  EXPECT_EQ(r.problem, FileProblem::bad_content);
  EXPECT_EQ(load(write("spaces", "2b7e1516 28aed2a6 abf71588 09cf4"), key, r), Status::bad_format);
  EXPECT_EQ(load(write("zero", std::string(16, '\0')), key, r), Status::invalid_argument);
  EXPECT_EQ(r.problem, FileProblem::weak_key);
  EXPECT_EQ(load(write("zerohex", std::string(32, '0')), key, r), Status::invalid_argument);
  EXPECT_EQ(key, Key{});
  EXPECT_STREQ(to_string(FileProblem::too_permissive), "too_permissive");
}

TEST_F(KeyFile, BootEpochIncrementsDurably) {
  const std::string path = write("epoch", "0\n");
  std::uint32_t epoch = 0;
  FileReport r;
  ASSERT_EQ(next_boot_epoch(path.c_str(), epoch, &r), Status::ok) << r.message;
  EXPECT_EQ(epoch, 1u);
  ASSERT_EQ(next_boot_epoch(path.c_str(), epoch, &r), Status::ok) << r.message;
  EXPECT_EQ(epoch, 2u);
  EXPECT_EQ(read_text(path), "2\n");
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0600u);
  EXPECT_NE(::access((path + ".tmp").c_str(), F_OK), 0);  // no temporary left behind

  write("top", "4294967294");
  ASSERT_EQ(next_boot_epoch((dir_ + "/top").c_str(), epoch, &r), Status::ok) << r.message;
  EXPECT_EQ(epoch, 4294967295u);
  epoch = 5;
  EXPECT_EQ(next_boot_epoch((dir_ + "/top").c_str(), epoch, &r), Status::out_of_range);
  EXPECT_EQ(epoch, 5u);
}

// read_boot_epoch: the value as written ("41" holds counter 41; the next boot epoch would be 42), nothing
// written (the file's text unchanged), and every refusal of next_boot_epoch for the same file.
TEST_F(KeyFile, ReadingTheBootEpochChecksItWithoutAdvancingIt) {
  const std::string path = write("epoch", "41\n");
  std::uint32_t counter = 0;
  FileReport r;
  ASSERT_EQ(read_boot_epoch(path.c_str(), counter, &r), Status::ok) << r.message;
  EXPECT_EQ(counter, 41u);
  EXPECT_EQ(read_text(path), "41\n");
  ASSERT_EQ(read_boot_epoch(write("top", "4294967294").c_str(), counter, &r), Status::ok) << r.message;
  EXPECT_EQ(counter, 4294967294u);
  counter = 9;
  EXPECT_EQ(read_boot_epoch((dir_ + "/missing").c_str(), counter, &r), Status::io_error);
  EXPECT_EQ(r.problem, FileProblem::cannot_open);
  EXPECT_NE(std::string(r.message).find("missing"), std::string::npos) << r.message;
  for (const char* bad : {"", "x", "-1", "4294967296", "1\n\n"}) {
    EXPECT_EQ(read_boot_epoch(write("bad", bad).c_str(), counter, &r), Status::bad_format) << bad;
    EXPECT_EQ(r.problem, FileProblem::bad_content) << bad;
  }
  EXPECT_EQ(read_boot_epoch(write("spent", "4294967295").c_str(), counter, &r), Status::out_of_range);
  EXPECT_EQ(read_boot_epoch(write("open", "3\n", 0644).c_str(), counter, &r), Status::permission_denied);
  EXPECT_EQ(r.problem, FileProblem::too_permissive);
  EXPECT_EQ(counter, 9u) << "untouched on every refusal";
}

TEST_F(KeyFile, BootEpochRefusesMissingBadOrExposedFiles) {
  std::uint32_t epoch = 9;
  FileReport r;
  EXPECT_EQ(next_boot_epoch((dir_ + "/missing").c_str(), epoch, &r), Status::io_error);  // never restarts at 0
  EXPECT_EQ(r.problem, FileProblem::cannot_open);
  for (const char* bad : {"", "x", "-1", "1 2", "4294967296", "12345678901", "1\n\n"}) {
    EXPECT_EQ(next_boot_epoch(write("bad", bad).c_str(), epoch, &r), Status::bad_format) << bad;
    EXPECT_EQ(r.problem, FileProblem::bad_content) << bad;
  }
  EXPECT_EQ(next_boot_epoch(write("open", "3\n", 0644).c_str(), epoch, &r), Status::permission_denied);
  EXPECT_EQ(r.problem, FileProblem::too_permissive);
  EXPECT_EQ(epoch, 9u);
}

}  // namespace
}  // namespace svfc::hal::secoc
