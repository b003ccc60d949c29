// A document set (figures/ and the documents that link them) is put in place whole or not at
// all: a disk that fills while it is written leaves neither (outputs.hpp).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>

#include <filesystem>
#include <string>
#include <vector>

#include "cmkf/format/input_error.hpp"
#include "outputs.hpp"

namespace {

namespace fs = std::filesystem;
using cmkf::reports::detail::FigureBlock;

// A file size limit stands in for a full disk: a write past it fails with EFBIG (SIGXFSZ
// ignored), as a write to a full disk fails with ENOSPC, in the flush of the partial file.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    old_handler_ = signal(SIGXFSZ, SIG_IGN);
    rlimit r = saved_;
    r.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &r);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    signal(SIGXFSZ, old_handler_);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

 private:
  rlimit saved_{};
  sighandler_t old_handler_ = SIG_DFL;
};

std::vector<FigureBlock> two_figures() {
  return {{"a", 1, "A", "<svg>a</svg>", "a", "figures/a.svg"},
          {"b", 2, "B", "<svg>b</svg>", "b", "figures/b.svg"}};
}

TEST(DocumentSet, AFullDiskWhileWritingTheDocumentsLeavesNoFigures) {
  const fs::path dir = fs::path(testing::TempDir()) / "document-set-full-disk";
  fs::remove_all(dir);
  fs::create_directories(dir);
  // The figures fit under the limit; the report does not.
  const std::string big(1 << 20, 'x');
  {
    const FileSizeLimit limit(64 * 1024);
    EXPECT_THROW(cmkf::reports::detail::write_document_set(
                     dir, two_figures(), {{"report.html", big}, {"report.md", "md"}}),
                 cmkf::io::InputError);
  }
  EXPECT_FALSE(fs::exists(dir / "report.html"));
  EXPECT_FALSE(fs::exists(dir / "report.md"));
  EXPECT_FALSE(fs::exists(dir / "figures" / "a.svg"));
  EXPECT_FALSE(fs::exists(dir / "figures")) << "an empty figures/ looks like a report's";
  for (const auto& e : fs::recursive_directory_iterator(dir))
    ADD_FAILURE() << "left behind: " << e.path();
  // And without the limit the same set is written whole.
  cmkf::reports::detail::write_document_set(dir, two_figures(),
                                            {{"report.html", big}, {"report.md", "md"}});
  EXPECT_TRUE(fs::exists(dir / "figures" / "b.svg"));
  EXPECT_EQ(fs::file_size(dir / "report.html"), big.size());
  fs::remove_all(dir);
}

}  // namespace
