// SPDX-License-Identifier: MIT
// The pipeline core (pipeline/*, not pipeline/io/) stays free of file
// formats and file I/O: none of its sources includes toml++, nlohmann-json,
// a file stream or a common/ header beyond wandrec_common_base.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

TEST(Layering, PipelineCoreIncludesNoFileFormatOrFileIo) {
  const std::vector<std::string> forbidden = {"<toml++",
                                              "<nlohmann",
                                              "<fstream>",
                                              "\"common/toml_reader.hpp\"",
                                              "<cstdio>",
                                              "\"common/csv_reader.hpp\"",
                                              "\"common/atomic_file.hpp\"",
                                              "\"pipeline/io/"};
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(fs::path(WANDREC_SOURCE_DIR) / "pipeline")) {
    const auto ext = e.path().extension();
    if (!e.is_regular_file() || (ext != ".cpp" && ext != ".hpp")) continue;
    ++files;
    std::ifstream in(e.path());
    std::string line;
    while (std::getline(in, line)) {
      if (!line.starts_with("#include")) continue;
      for (const auto& f : forbidden) {
        EXPECT_EQ(line.find(f), std::string::npos) << e.path() << ": " << line;
      }
    }
  }
  EXPECT_GE(files, 20u);  // the directory was found and read
}
