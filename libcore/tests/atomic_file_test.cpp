#include "gridwalk/core/atomic_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>

#include "gridwalk/core/error.hpp"

namespace gridwalk {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gridwalk_atomic_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  size_t file_count() const {
    return static_cast<size_t>(
        std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }
  fs::path dir_;
};

TEST_F(AtomicFileTest, WritesBytesAndLeavesNoTemporary) {
  const std::string path = (dir_ / "a.txt").string();
  write_bytes_atomically(path, "hello");
  EXPECT_EQ(read_file(path), "hello");
  EXPECT_EQ(file_count(), 1u);
}

TEST_F(AtomicFileTest, TemporaryKeepsTheExtension) {
  const std::string path = (dir_ / "b.pfm").string();
  std::string seen;
  write_file_atomically(path, [&](const std::string& tmp) {
    seen = tmp;
    write_bytes_atomically(tmp, "x");
    return true;
  });
  EXPECT_EQ(fs::path(seen).extension(), ".pfm");
  EXPECT_NE(seen, path);
}

TEST_F(AtomicFileTest, FailedWriterLeavesOldContentAndNoTemporary) {
  const std::string path = (dir_ / "c.txt").string();
  write_bytes_atomically(path, "old");
  EXPECT_THROW(write_file_atomically(path,
                                     [&](const std::string& tmp) {
                                       write_bytes_atomically(tmp, "half");
                                       throw std::runtime_error("boom");
                                       return true;
                                     }),
               std::runtime_error);
  EXPECT_EQ(read_file(path), "old");
  EXPECT_EQ(file_count(), 1u);
  EXPECT_THROW(write_file_atomically(path, [](const std::string&) { return false; }), InputError);
  EXPECT_EQ(read_file(path), "old");
}

TEST_F(AtomicFileTest, MissingFolderAndMissingFileNameThePath) {
  try {
    write_bytes_atomically((dir_ / "nope" / "d.txt").string(), "x");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nope"), std::string::npos) << e.what();
  }
  try {
    read_file((dir_ / "missing.txt").string());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.txt"), std::string::npos) << e.what();
  }
}

TEST(FieldErrorsTest, NamesEveryField) {
  FieldErrors errors;
  EXPECT_TRUE(errors.empty());
  errors.add("window", "8", "an odd number >= 3");
  errors.add("threads", "0", ">= 1");
  EXPECT_EQ(errors.message(),
            "window = 8 (expected an odd number >= 3); threads = 0 (expected >= 1)");
  EXPECT_THROW(errors.throw_if_any("matcher"), InputError);
  EXPECT_EQ(format_number(0.5), "0.5");
  EXPECT_EQ(format_number(1e-6), "1e-06");
}

}  // namespace
}  // namespace gridwalk
