#include "devices/atomic_file.hpp"

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include "tests/text.hpp"

namespace {

using test_text::read_text;

namespace fs = std::filesystem;
using devices::write_file_atomically;
using testing::HasSubstr;

// Owns a fresh directory per test under testing::TempDir(), removed afterwards.
class AtomicFile : public testing::Test {
 protected:
  void SetUp() override {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(testing::TempDir()) / (std::string("atomic_file_") + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The names in `dir`, hidden ones (the temporary files) included.
  static std::set<std::string> entries(const fs::path& dir) {
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir))
      names.insert(entry.path().filename().string());
    return names;
  }

  fs::path dir_;
};

TEST_F(AtomicFile, WritesAndReplacesAFileLeavingNoTemporary) {
  const fs::path file = dir_ / "out.txt";
  write_file_atomically(file, "first\n", "test");
  EXPECT_EQ(read_text(file), "first\n");
  write_file_atomically(file, "second, longer\n", "test");
  EXPECT_EQ(read_text(file), "second, longer\n");
  write_file_atomically(file, "", "test");
  EXPECT_EQ(read_text(file), "");
  EXPECT_EQ(entries(dir_), std::set<std::string>{"out.txt"});
}

TEST_F(AtomicFile, ModeIs0644WhateverTheUmask) {
  // mkostemp creates 0600 files and open() would apply the umask; the helper sets 0644 itself.
  const mode_t old_umask = ::umask(0077);
  const fs::path file = dir_ / "mode.txt";
  write_file_atomically(file, "x", "test");
  ::umask(old_umask);
  struct stat info {};
  ASSERT_EQ(::stat(file.c_str(), &info), 0);
  EXPECT_EQ(info.st_mode & 07777, 0644U);
}

TEST_F(AtomicFile, MissingDirectoryThrowsNamingTheFile) {
  const fs::path file = dir_ / "no_such_dir" / "out.txt";
  try {
    write_file_atomically(file, "x", "who_writes");
    ADD_FAILURE() << "wrote into a missing directory";
  } catch (const std::system_error& e) {
    EXPECT_EQ(e.code(), std::errc::no_such_file_or_directory);
    EXPECT_EQ(std::string(e.what()), "who_writes: cannot create a temporary file for '" +
                                         file.string() +
                                         "': " + std::generic_category().message(ENOENT));
  }
  EXPECT_TRUE(entries(dir_).empty());
}

TEST_F(AtomicFile, FailedRenameRemovesTheTemporary) {
  // A non-empty directory in the way: the rename over it fails whoever runs the test
  // (permission bits would not stop root).
  const fs::path file = dir_ / "occupied";
  fs::create_directories(file / "inside");
  try {
    write_file_atomically(file, "x", "test");
    ADD_FAILURE() << "renamed over a directory";
  } catch (const std::system_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("test: cannot rename '"));
    EXPECT_THAT(e.what(), HasSubstr("' to '" + file.string() + "': "));
  }
  EXPECT_EQ(entries(dir_), std::set<std::string>{"occupied"});
}

// A symbolic link is written through: its target gets the text, atomically beside itself, and
// the link stays a link. A link to nothing and a target that is no regular file are refused,
// and nothing is left behind.
TEST_F(AtomicFile, WritesThroughASymbolicLinkAndRefusesWhatIsNoRegularFile) {
  fs::create_directories(dir_ / "archive");
  const fs::path target = dir_ / "archive" / "coefficients.yaml";
  write_file_atomically(target, "old\n", "test");
  const fs::path link = dir_ / "current.yaml";
  fs::create_symlink("archive/coefficients.yaml", link);
  write_file_atomically(link, "new\n", "test");
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(link)));
  EXPECT_EQ(fs::read_symlink(link), "archive/coefficients.yaml");
  EXPECT_EQ(read_text(target), "new\n");
  EXPECT_EQ(entries(dir_ / "archive"), std::set<std::string>{"coefficients.yaml"});

  const fs::path dangling = dir_ / "dangling.yaml";
  fs::create_symlink("missing/nothing.yaml", dangling);
  try {
    write_file_atomically(dangling, "text\n", "test");
    ADD_FAILURE() << "wrote through a link to nothing";
  } catch (const std::system_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("test: cannot write through the symbolic link '" +
                                    dangling.string() + "'"));
  }
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dangling)));

  const fs::path fifo = dir_ / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  fs::create_symlink("fifo", dir_ / "to-fifo");
  for (const fs::path& file : {fifo, dir_ / "to-fifo"}) {
    SCOPED_TRACE(file.string());
    try {
      write_file_atomically(file, "text\n", "test");
      ADD_FAILURE() << "replaced what is no regular file";
    } catch (const std::system_error& e) {
      EXPECT_THAT(e.what(),
                  HasSubstr("test: cannot replace the non-regular file '" + fifo.string() + "'"));
    }
  }
  EXPECT_TRUE(fs::is_fifo(fs::symlink_status(fifo)));
  EXPECT_EQ(entries(dir_),
            (std::set<std::string>{"archive", "current.yaml", "dangling.yaml", "fifo", "to-fifo"}));
}

// A batch replaces every file (with one sync for all) and leaves no temporary. When a rename
// fails midway, the files before it have their new text, the rest their old one, and no
// temporary of any is left; a file that cannot be replaced is refused before any is written.
TEST_F(AtomicFile, ABatchReplacesEachFileOrLeavesItAsItWas) {
  std::vector<std::string> names;
  for (int i = 0; i < 5; ++i)
    names.push_back("figure-" + std::to_string(i) + ".svg");
  const auto batch = [&](const std::string& text) {
    std::vector<devices::FileText> files;
    for (const std::string& name : names)
      files.push_back({dir_ / name, text});
    return files;
  };
  const std::string first = "first\n";
  devices::write_files_atomically(batch(first), "test");
  EXPECT_EQ(entries(dir_), std::set<std::string>(names.begin(), names.end()));
  for (const std::string& name : names)
    EXPECT_EQ(read_text(dir_ / name), first);

  // The fourth is now a non-empty directory: its rename fails (whoever runs the test).
  fs::remove(dir_ / names[3]);
  fs::create_directories(dir_ / names[3] / "inside");
  const std::string second = "second\n";
  try {
    devices::write_files_atomically(batch(second), "test");
    ADD_FAILURE() << "renamed over a directory";
  } catch (const std::system_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("' to '" + (dir_ / names[3]).string() + "': "));
  }
  EXPECT_EQ(entries(dir_), std::set<std::string>(names.begin(), names.end()));
  for (int i : {0, 1, 2})
    EXPECT_EQ(read_text(dir_ / names[i]), second) << names[i];
  EXPECT_EQ(read_text(dir_ / names[4]), first);

  // A FIFO among them: refused before anything is written.
  fs::remove_all(dir_ / names[3]);
  ASSERT_EQ(::mkfifo((dir_ / names[3]).c_str(), 0600), 0);
  EXPECT_THROW(devices::write_files_atomically(batch("third\n"), "test"), std::system_error);
  EXPECT_EQ(entries(dir_), std::set<std::string>(names.begin(), names.end()));
  EXPECT_EQ(read_text(dir_ / names[0]), second);
}

TEST(UniqueFd, ClosesTheDescriptorWhenItGoesOutOfScope) {
  int raw = -1;
  {
    const devices::UniqueFd fd(::open("/dev/null", O_RDONLY | O_CLOEXEC));
    ASSERT_TRUE(fd.valid());
    raw = fd.get();
  }
  EXPECT_EQ(::fcntl(raw, F_GETFD), -1);
  EXPECT_EQ(errno, EBADF);
}

}  // namespace
