// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/io/zip.h"

#include <zip.h>

#include <filesystem>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"

namespace smplcap::io {

namespace {

std::string zip_error_message(int code) {
  zip_error_t err;
  zip_error_init_with_code(&err, code);
  std::string msg = zip_error_strerror(&err);
  zip_error_fini(&err);
  return msg;
}

}  // namespace

struct ZipReader::Impl {
  zip_t* archive = nullptr;
  ~Impl() {
    if (archive) zip_discard(archive);
  }
};

ZipReader::ZipReader(const std::string& path) : path_(path), impl_(std::make_unique<Impl>()) {
  std::error_code ec;
  SMPLCAP_CHECK(std::filesystem::exists(path, ec), IoError, path, ": no such file");
  SMPLCAP_CHECK(!std::filesystem::is_directory(path, ec), IoError, path, ": is a folder, expected a file");
  int code = 0;
  impl_->archive = zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &code);
  if (!impl_->archive) {
    if (code == ZIP_ER_OPEN || code == ZIP_ER_READ || code == ZIP_ER_NOENT || code == ZIP_ER_SEEK ||
        code == ZIP_ER_MEMORY) {
      throw IoError(str(path, ": cannot open: ", zip_error_message(code)));
    }
    throw FormatError(str(path, ": not a valid zip archive (", zip_error_message(code), ")"));
  }
}

ZipReader::~ZipReader() = default;
ZipReader::ZipReader(ZipReader&&) noexcept = default;
ZipReader& ZipReader::operator=(ZipReader&&) noexcept = default;

std::vector<std::string> ZipReader::names() const {
  std::vector<std::string> out;
  zip_int64_t n = zip_get_num_entries(impl_->archive, 0);
  for (zip_int64_t i = 0; i < n; ++i) {
    const char* name = zip_get_name(impl_->archive, static_cast<zip_uint64_t>(i), ZIP_FL_ENC_GUESS);
    if (name) out.emplace_back(name);
  }
  return out;
}

bool ZipReader::has(const std::string& name) const {
  return zip_name_locate(impl_->archive, name.c_str(), 0) >= 0;
}

std::string ZipReader::read(const std::string& name) const {
  zip_int64_t idx = zip_name_locate(impl_->archive, name.c_str(), 0);
  SMPLCAP_CHECK(idx >= 0, FormatError, path_, ": the archive has no entry '", name, "'");
  zip_stat_t st;
  zip_stat_init(&st);
  SMPLCAP_CHECK(zip_stat_index(impl_->archive, static_cast<zip_uint64_t>(idx), 0, &st) == 0, FormatError,
                path_, ": entry '", name, "': cannot stat: ", zip_strerror(impl_->archive));
  zip_file_t* f = zip_fopen_index(impl_->archive, static_cast<zip_uint64_t>(idx), 0);
  SMPLCAP_CHECK(f != nullptr, FormatError, path_, ": entry '", name, "': cannot open: ",
                zip_strerror(impl_->archive));
  std::string out;
  // Read in chunks rather than trusting the declared size (a corrupt header may claim terabytes).
  const bool size_known = (st.valid & ZIP_STAT_SIZE) != 0;
  // Reserve what the entry can hold: a stored entry no more than its compressed bytes, a deflated
  // one no more than 1032 times them (deflate's limit). A larger declared size is refused before
  // anything is allocated, and reading stops at the declared size.
  const bool comp_known = (st.valid & ZIP_STAT_COMP_SIZE) != 0 && (st.valid & ZIP_STAT_COMP_METHOD) != 0;
  if (size_known && comp_known && (st.comp_method == ZIP_CM_STORE || st.comp_method == ZIP_CM_DEFLATE)) {
    const zip_uint64_t most = st.comp_method == ZIP_CM_STORE       ? st.comp_size
                              : st.comp_size > (zip_uint64_t(1) << 50) ? ~zip_uint64_t(0)
                                                                       : st.comp_size * 1032 + 64;
    if (st.size > most) {
      zip_fclose(f);
      throw FormatError(str(path_, ": entry '", name, "' declares ", st.size, " bytes, more than its ", st.comp_size,
                            " compressed bytes can hold"));
    }
  }
  if (size_known && st.size < (zip_uint64_t(1) << 28)) out.reserve(static_cast<size_t>(st.size));
  char buf[1 << 16];
  while (true) {
    zip_int64_t n = zip_fread(f, buf, sizeof buf);
    if (n < 0) {
      std::string msg = zip_error_strerror(zip_file_get_error(f));
      zip_fclose(f);
      throw FormatError(str(path_, ": entry '", name, "' is corrupt: ", msg));
    }
    if (n == 0) break;
    if (size_known && out.size() + static_cast<size_t>(n) > st.size) {
      zip_fclose(f);
      throw FormatError(str(path_, ": entry '", name, "' holds more than the ", st.size, " bytes it declares"));
    }
    out.append(buf, static_cast<size_t>(n));
  }
  int rc = zip_fclose(f);
  SMPLCAP_CHECK(rc == 0, FormatError, path_, ": entry '", name, "' is corrupt: ", zip_error_message(rc));
  SMPLCAP_CHECK(!size_known || out.size() == st.size, FormatError, path_, ": entry '", name, "' is truncated (",
                out.size(), " of ", st.size, " bytes)");
  return out;
}

void write_zip(const std::string& path, const std::vector<ZipEntry>& entries, bool compress) {
  if (entries.empty()) {
    // libzip writes nothing for an empty archive; an empty zip is just its end-of-directory record.
    write_file_atomically(path, std::string("PK\x05\x06", 4) + std::string(18, '\0'));
    return;
  }
  write_atomically(path, [&](const std::string& tmp) {
    int code = 0;
    zip_t* za = zip_open(tmp.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &code);
    SMPLCAP_CHECK(za != nullptr, IoError, path, ": cannot create: ", zip_error_message(code));
    auto fail = [&](const std::string& what) {
      std::string msg = zip_strerror(za);
      zip_discard(za);
      throw IoError(str(path, ": ", what, ": ", msg));
    };
    for (const auto& [name, bytes] : entries) {
      // The buffer must outlive zip_close(); `entries` does.
      zip_source_t* src = zip_source_buffer(za, bytes.data(), bytes.size(), 0);
      if (!src) fail(str("cannot add entry '", name, "'"));
      zip_int64_t idx = zip_file_add(za, name.c_str(), src, ZIP_FL_OVERWRITE | ZIP_FL_ENC_UTF_8);
      if (idx < 0) {
        zip_source_free(src);
        fail(str("cannot add entry '", name, "'"));
      }
      if (zip_set_file_compression(za, static_cast<zip_uint64_t>(idx), compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE,
                                   0) != 0) {
        fail(str("cannot set compression of entry '", name, "'"));
      }
    }
    if (zip_close(za) != 0) fail("cannot finish writing the archive (disk full?)");
  });
}

}  // namespace smplcap::io
