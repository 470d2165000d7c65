#include "core/gl/shader.h"

#include <optional>
#include <regex>
#include <sstream>
#include <vector>

#include "core/error.h"
#include "core/gl/gl.h"

namespace mugen::gl {

namespace {

const char* stageName(unsigned int stage) {
  switch (stage) {
    case GL_VERTEX_SHADER: return "vertex";
    case GL_FRAGMENT_SHADER: return "fragment";
    case GL_GEOMETRY_SHADER: return "geometry";
    case GL_COMPUTE_SHADER: return "compute";
    default: return "unknown stage";
  }
}

// Mesa and NVIDIA logs say "0:LINE(COL)" or "0(LINE)"; quote that line of the source so the error
// is readable without the source at hand.
std::string quoteLines(const std::string& log, const std::string& source) {
  std::vector<std::string> lines;
  std::istringstream in(source);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  std::ostringstream out;
  out << log;
  static const std::regex kLineRef(R"((?:^|\n)\s*\d+[:(](\d+))");
  std::smatch m;
  if (std::regex_search(log, m, kLineRef)) {
    const int line = std::stoi(m[1].str());
    if (line >= 1 && line <= static_cast<int>(lines.size()))
      out << "\n  at line " << line << ": " << lines[line - 1];
  }
  return out.str();
}

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\0')) s.pop_back();
  return s;
}

// When the shader's or program's `status` (GL_COMPILE_STATUS, GL_LINK_STATUS) says it failed, its
// info log, trimmed (getIv/getLog: glGetShaderiv/glGetShaderInfoLog or the program pair).
template <typename GetIv, typename GetLog>
std::optional<std::string> failureLog(GLuint id, GLenum status, GetIv getIv, GetLog getLog) {
  GLint ok = 0;
  getIv(id, status, &ok);
  if (ok) return std::nullopt;
  GLint len = 0;
  getIv(id, GL_INFO_LOG_LENGTH, &len);
  std::string log(std::max(len, 1), '\0');
  getLog(id, len, nullptr, log.data());
  return trimmed(log);
}

}  // namespace

unsigned int compileShader(const std::string& name, unsigned int stage,
                           const std::string& source) {
  const std::string where = "shader '" + name + "' (" + stageName(stage) + ")";
  const GLuint shader = glCreateShader(stage);
  MUGEN_CHECK(shader != 0, where, "glCreateShader failed (is a GL context current?)");
  const char* src = source.c_str();
  glShaderSource(shader, 1, &src, nullptr);
  glCompileShader(shader);
  if (const auto log = failureLog(shader, GL_COMPILE_STATUS, glGetShaderiv, glGetShaderInfoLog)) {
    glDeleteShader(shader);
    throw Error(where, "compile failed: " + quoteLines(*log, source));
  }
  return shader;
}

ShaderProgram::ShaderProgram(const std::string& name, const ShaderSources& sources) : name_(name) {
  MUGEN_CHECK(!sources.vertex.empty() && !sources.fragment.empty(), "shader '" + name + "'",
              "needs a vertex and a fragment stage");
  std::vector<GLuint> shaders;
  try {
    shaders.push_back(compileShader(name, GL_VERTEX_SHADER, sources.vertex));
    if (!sources.geometry.empty())
      shaders.push_back(compileShader(name, GL_GEOMETRY_SHADER, sources.geometry));
    shaders.push_back(compileShader(name, GL_FRAGMENT_SHADER, sources.fragment));
  } catch (...) {
    for (GLuint s : shaders) glDeleteShader(s);
    throw;
  }
  program_ = glCreateProgram();
  for (GLuint s : shaders) glAttachShader(program_, s);
  glLinkProgram(program_);
  for (GLuint s : shaders) {
    glDetachShader(program_, s);
    glDeleteShader(s);
  }
  if (const auto log = failureLog(program_, GL_LINK_STATUS, glGetProgramiv, glGetProgramInfoLog)) {
    glDeleteProgram(program_);
    program_ = 0;
    throw Error("shader '" + name + "' (link)", "link failed: " + *log);
  }
}

ShaderProgram::~ShaderProgram() {
  if (program_) glDeleteProgram(program_);
}

ShaderProgram::ShaderProgram(ShaderProgram&& other) noexcept { *this = std::move(other); }

ShaderProgram& ShaderProgram::operator=(ShaderProgram&& other) noexcept {
  if (this != &other) {
    if (program_) glDeleteProgram(program_);
    name_ = std::move(other.name_);
    program_ = other.program_;
    locations_ = std::move(other.locations_);
    other.program_ = 0;
  }
  return *this;
}

void ShaderProgram::use() const { glUseProgram(program_); }

int ShaderProgram::location(const std::string& uniform) const {
  auto it = locations_.find(uniform);
  if (it != locations_.end()) return it->second;
  const int loc = glGetUniformLocation(program_, uniform.c_str());
  locations_.emplace(uniform, loc);
  return loc;
}

void ShaderProgram::set(const std::string& u, int v) const { glUniform1i(location(u), v); }
void ShaderProgram::set(const std::string& u, float v) const { glUniform1f(location(u), v); }
void ShaderProgram::set(const std::string& u, const Eigen::Vector2f& v) const {
  glUniform2fv(location(u), 1, v.data());
}
void ShaderProgram::set(const std::string& u, const Eigen::Vector3f& v) const {
  glUniform3fv(location(u), 1, v.data());
}
void ShaderProgram::set(const std::string& u, const Eigen::Vector4f& v) const {
  glUniform4fv(location(u), 1, v.data());
}
// Eigen is column-major by default, as GL expects: no transpose.
void ShaderProgram::set(const std::string& u, const Eigen::Matrix3f& m) const {
  glUniformMatrix3fv(location(u), 1, GL_FALSE, m.data());
}
void ShaderProgram::set(const std::string& u, const Eigen::Matrix4f& m) const {
  glUniformMatrix4fv(location(u), 1, GL_FALSE, m.data());
}

}  // namespace mugen::gl
