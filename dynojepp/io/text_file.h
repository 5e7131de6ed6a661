// Small text-file helpers shared by the library's readers and the apps.
#ifndef DYNOJEPP_IO_TEXT_FILE_H_
#define DYNOJEPP_IO_TEXT_FILE_H_

#include <string>
#include <vector>

namespace dynojepp {

// The whole file, bytes as they are. Throws ParseError "<path>: cannot open
// file" if it cannot be opened.
std::string ReadTextFile(const std::string& path);

// Writes (truncates) the file; false if it cannot be opened or written.
bool WriteTextFile(const std::string& path, const std::string& text);
// The same, bytes as they are (binary); throws std::runtime_error
// "<path>: cannot be opened for writing" / "<path>: write failed".
void WriteTextFileOrThrow(const std::string& path, const std::string& text);

// The non-empty items of a separated list: "a,,b," -> {"a", "b"} (flag
// values such as --configs=a,b).
std::vector<std::string> SplitList(const std::string& text,
                                   char separator = ',');

}  // namespace dynojepp

#endif  // DYNOJEPP_IO_TEXT_FILE_H_
