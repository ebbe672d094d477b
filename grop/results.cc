#include "grop/results.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string_view>
#include <thread>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/version.h"

namespace grop {

namespace {

// RFC 4180 quoting. Hand-written: Debian ships no maintained C++ CSV library, and the format here
// is six columns of which only `message` can hold commas, quotes or line breaks.
std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"')
      q += "\"\"";
    else
      q += c;
  }
  return q + "\"";
}

std::string FormatDouble(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  // Shortest representation that reads back to the same double.
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, end);
}

bool ParseDouble(std::string_view s, double* out) {
  if (s == "nan" || s == "NaN") {
    *out = std::nan("");
    return true;
  }
  if (s == "inf" || s == "Inf") {
    *out = INFINITY;
    return true;
  }
  if (s == "-inf" || s == "-Inf") {
    *out = -INFINITY;
    return true;
  }
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
  return ec == std::errc() && end == s.data() + s.size() && !s.empty();
}

// Splits one CSV record starting at `pos`; returns false when the text ends inside a quoted field
// or before the record's newline (a truncated record). Advances pos past the newline.
bool NextRecord(std::string_view text, size_t& pos, std::vector<std::string>& fields,
                bool& bad_quote) {
  fields.assign(1, "");
  bad_quote = false;
  bool quoted = false, in_quotes = false;
  size_t i = pos;
  while (i < text.size()) {
    const char c = text[i];
    if (in_quotes) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          fields.back() += '"';
          i += 2;
          continue;
        }
        in_quotes = false;
        ++i;
        continue;
      }
      fields.back() += c;
      ++i;
      continue;
    }
    if (c == '"') {
      if (!fields.back().empty() || quoted) bad_quote = true;
      quoted = in_quotes = true;
      ++i;
    } else if (c == ',') {
      fields.emplace_back();
      quoted = false;
      ++i;
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      pos = i + 1;
      return true;
    } else {
      if (quoted) bad_quote = true;
      fields.back() += c;
      ++i;
    }
  }
  return false;  // no newline: truncated (or quote left open)
}

}  // namespace

const char* StatusName(Status s) {
  switch (s) {
    case Status::kOk:
      return "ok";
    case Status::kFallback:
      return "fallback";
    case Status::kError:
      return "error";
  }
  return "error";
}

std::string FormatResultRow(const ResultRow& row) {
  std::string r;
  if (row.R) {
    const auto v = RowMajor(*row.R);
    for (size_t i = 0; i < v.size(); ++i) {
      if (i) r += ' ';
      r += FormatDouble(v[i]);
    }
  }
  std::string line = CsvField(row.pair_id);
  for (const std::string& field : {r, FormatDouble(row.score), FormatDouble(row.time_s),
                                   std::string(StatusName(row.status)), CsvField(row.message)}) {
    line += ',';
    line += field;
  }
  line += '\n';
  return line;
}

ResultsFile ParseResults(std::string_view text, const std::string& file) {
  ResultsFile out;
  size_t pos = 0;
  std::vector<std::string> f;
  bool bad_quote = false;
  int line = 2;  // line number of the next record (the header is line 1)
  size_t start = 0;
  if (!NextRecord(text, pos, f, bad_quote)) {
    if (text.empty()) throw FormatError(file, "line 1", "empty file (expected the header)");
    throw FormatError(file, "line 1", "the header line is incomplete");
  }
  std::string header;
  for (size_t i = 0; i < f.size(); ++i) header += (i ? "," : "") + f[i];
  if (!header.empty() && static_cast<unsigned char>(header[0]) == 0xEF)  // UTF-8 BOM
    header.erase(0, 3);
  if (header != kResultsHeader)
    throw FormatError(file, "line 1",
                      "header is " + Quoted(header) + ", expected " + Quoted(kResultsHeader));
  out.complete_bytes = pos;
  while (pos < text.size()) {
    start = pos;
    const int record_line = line;
    if (!NextRecord(text, pos, f, bad_quote)) {
      out.truncated_tail_bytes = text.size() - start;
      break;
    }
    line += static_cast<int>(std::count(text.begin() + start, text.begin() + pos, '\n'));
    out.complete_bytes = pos;
    const std::string where = "line " + std::to_string(record_line);
    if (f.size() == 1 && f[0].empty()) continue;  // blank line
    if (bad_quote) throw FormatError(file, where, "malformed quoting");
    if (f.size() != 6)
      throw FormatError(file, where,
                        "expected 6 columns (" + std::string(kResultsHeader) + "), got " +
                            std::to_string(f.size()));
    ResultRow row;
    row.line = record_line;
    row.pair_id = f[0];
    if (row.pair_id.empty()) throw FormatError(file, where + ", column pair_id", "empty pair id");
    // R: parse leniently; problems are kept for evaluation.
    if (!f[1].empty()) {
      std::istringstream rs(f[1]);
      std::vector<double> v;
      std::string tok;
      bool ok = true;
      while (rs >> tok) {
        double d;
        if (!ParseDouble(tok, &d)) {
          ok = false;
          row.R_problem = "R has a non-number " + Quoted(tok);
          break;
        }
        v.push_back(d);
      }
      if (ok && v.size() != 9) {
        row.R_problem = "R has " + std::to_string(v.size()) + " numbers, expected 9";
      } else if (ok) {
        const Mat3 m = Mat3FromRowMajor(v.data());
        std::string why;
        if (!IsRotation(m, 1e-3, &why))
          row.R_problem = "R " + why;
        else
          row.R = m;
      }
    } else {
      row.R_problem = "R is empty";
    }
    if (f[2].empty())
      row.score = std::nan("");
    else if (!ParseDouble(f[2], &row.score))
      throw FormatError(file, where + ", column score", "not a number: " + Quoted(f[2]));
    if (f[3].empty())
      row.time_s = std::nan("");
    else if (!ParseDouble(f[3], &row.time_s))
      throw FormatError(file, where + ", column time_s", "not a number: " + Quoted(f[3]));
    if (f[4] == "ok")
      row.status = Status::kOk;
    else if (f[4] == "fallback")
      row.status = Status::kFallback;
    else if (f[4] == "error")
      row.status = Status::kError;
    else
      throw FormatError(file, where + ", column status",
                        Quoted(f[4]) + " is not one of ok, fallback, error");
    row.message = f[5];
    out.rows.push_back(std::move(row));
  }
  return out;
}

ResultsFile ReadResults(const std::filesystem::path& path) {
  return ParseResults(ReadFile(path), path.string());
}

std::filesystem::path ProvenancePath(const std::filesystem::path& results_csv) {
  std::filesystem::path p = results_csv;
  if (p.extension() == ".csv") return p.replace_extension(".json");
  return p.string() + ".json";
}

Json ResultOptions(const Json& provenance) {
  if (!provenance.is_object() || !provenance.contains("method")) return nullptr;
  const Json& m = provenance["method"];
  if (!m.is_object() || !m.contains("options") || !m["options"].is_object()) return nullptr;
  Json options = m["options"];
  if (m.contains("speed_only_options") && m["speed_only_options"].is_array())
    for (const Json& name : m["speed_only_options"])
      if (name.is_string()) options.erase(name.get<std::string>());
  return options;
}

Json ResultInputs(const Json& provenance) {
  if (!provenance.is_object() || !provenance.contains("method")) return nullptr;
  const Json& m = provenance["method"];
  if (!m.is_object() || !m.contains("inputs") || !m["inputs"].is_object()) return nullptr;
  Json out = Json::object();
  for (const auto& [name, file] : m["inputs"].items())
    out[name] = file.is_object() && file.contains("sha256") ? file["sha256"] : Json();
  return out;
}

Json ParseProvenance(std::string_view text, const std::string& file) {
  JsonIn in(file);
  Json j = in.Parse(text);
  in.Object(j, "");
  return j;
}

std::optional<Json> ReadProvenance(const std::filesystem::path& results_csv) {
  const auto p = ProvenancePath(results_csv);
  std::error_code ec;
  if (!std::filesystem::exists(p, ec)) return std::nullopt;
  return ParseProvenance(ReadFile(p), p.string());
}

namespace {

// The nearest folder at or above `dir` that holds `.git` (a folder, or a file in a linked
// worktree), or "" when there is none.
std::filesystem::path WorkTreeRoot(std::filesystem::path dir) {
  std::error_code ec;
  for (;;) {
    if (std::filesystem::exists(dir / ".git", ec)) return dir;
    if (!dir.has_parent_path() || dir.parent_path() == dir) return {};
    dir = dir.parent_path();
  }
}

bool IsWithin(const std::filesystem::path& file, const std::filesystem::path& root) {
  auto r = root.begin();
  for (auto f = file.begin(); r != root.end(); ++r, ++f)
    if (f == file.end() || *f != *r) return false;
  return true;
}

}  // namespace

std::string RecordedPath(const std::filesystem::path& file,
                         const std::filesystem::path& results_file) {
  const std::filesystem::path abs = std::filesystem::absolute(file).lexically_normal();
  const std::filesystem::path folder =
      std::filesystem::absolute(results_file).lexically_normal().parent_path();
  const std::filesystem::path root = WorkTreeRoot(folder);
  if (root.empty() || !IsWithin(abs, root)) return abs.string();
  return abs.lexically_relative(folder).string();
}

std::filesystem::path ResolveRecordedPath(const std::string& recorded,
                                          const std::filesystem::path& results_file) {
  const std::filesystem::path p(recorded);
  if (p.empty() || p.is_absolute()) return p;
  return (std::filesystem::absolute(results_file).parent_path() / p).lexically_normal();
}

Json BuildAndMachineInfo() {
  Json j;
  j["grop_version"] = VersionString();
  j["git_revision"] = GitRevision();
  j["build_type"] = BuildType();
  char host[256] = {0};
  if (::gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "unknown");
  std::string cpu = "unknown";
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string l; std::getline(cpuinfo, l);) {
    if (l.rfind("model name", 0) == 0) {
      auto c = l.find(':');
      if (c != std::string::npos) cpu = l.substr(c + 2);
      break;
    }
  }
  j["machine"] = {
      {"hostname", host}, {"cpu", cpu}, {"logical_cores", std::thread::hardware_concurrency()}};
  return j;
}

std::string UtcTimestamp() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

namespace {

// Writes all of `data` to `fd`; false with errno set when it cannot. A short write (the disk
// filled up part-way) is retried, and the retry says why.
bool WriteAll(int fd, std::string_view data) {
  while (!data.empty()) {
    const ssize_t n = ::write(fd, data.data(), data.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return false;
    if (n == 0) {
      errno = EIO;
      return false;
    }
    data.remove_prefix(static_cast<size_t>(n));
  }
  return true;
}

}  // namespace

ResultsAppender::ResultsAppender(const std::filesystem::path& path) : path_(path) {
  std::error_code ec;
  if (path.has_parent_path()) {
    std::filesystem::create_directories(path.parent_path(), ec);
    if (ec) throw IoError(path.parent_path().string() + ": cannot create folder: " + ec.message());
  }
  const bool fresh =
      !std::filesystem::exists(path, ec) || std::filesystem::file_size(path, ec) == 0;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw IoError(path.string() + ": cannot open for appending: " + std::strerror(errno));
  if (fresh && !WriteAll(fd_, std::string(kResultsHeader) + "\n")) {
    const std::string err = std::strerror(errno);
    // A torn header would make the file look like someone else's results: leave it empty.
    [[maybe_unused]] const int rc = ::ftruncate(fd_, 0);
    ::close(fd_);
    fd_ = -1;
    throw IoError(path.string() + ": write failed: " + err);
  }
}

ResultsAppender::~ResultsAppender() {
  if (fd_ >= 0) ::close(fd_);
}

void ResultsAppender::Append(const ResultRow& row) {
  if (!failed_.empty()) throw IoError(failed_);
  if (fd_ < 0) throw IoError(path_.string() + ": write after close");
  if (!WriteAll(fd_, FormatResultRow(row))) {
    failed_ = path_.string() + ": write failed: " + std::strerror(errno);
    throw IoError(failed_);
  }
}

void ResultsAppender::Close() {
  if (fd_ < 0) return;
  const int rc = ::close(fd_);  // not retried on EINTR: Linux has closed the descriptor anyway
  fd_ = -1;
  if (rc != 0 && errno != EINTR)
    throw IoError(path_.string() + ": write failed on close: " + std::strerror(errno));
}

}  // namespace grop
