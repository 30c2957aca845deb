#pragma once
/// Writing a file so that a crash or a full disk never leaves half of it: the text goes to a
/// temporary file in the same directory, is flushed with fsync and renamed over `path`, so
/// `path` is either the old file or the complete new one. An existing file's permissions
/// are kept. Setup-time code: allocates, throws std::runtime_error ("cannot ...: strerror").

#include <string>

namespace parakin {

void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace parakin
