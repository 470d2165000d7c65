// GLSL programs: compile and link with errors that name the program, the stage and the driver's
// log (with the offending source line quoted), and uniform setters by name.
#pragma once

#include <Eigen/Core>
#include <string>
#include <unordered_map>

namespace mugen::gl {

struct ShaderSources {
  std::string vertex = {};
  std::string fragment = {};
  std::string geometry = {};  // optional
};

class ShaderProgram {
 public:
  ShaderProgram() = default;
  // `name` appears in every error ("shader 'studio.room' (fragment): 0:12(3): error: ...").
  ShaderProgram(const std::string& name, const ShaderSources& sources);
  ~ShaderProgram();
  // Movable only: the move operations leave copying deleted.
  ShaderProgram(ShaderProgram&& other) noexcept;
  ShaderProgram& operator=(ShaderProgram&& other) noexcept;

  void use() const;
  unsigned int id() const { return program_; }
  const std::string& name() const { return name_; }

  // -1 when the program has no active uniform of that name (GL drops unused ones).
  int location(const std::string& uniform) const;
  // Setters on the program in use; an absent uniform is ignored (it may be optimised away).
  void set(const std::string& uniform, int v) const;
  void set(const std::string& uniform, float v) const;
  void set(const std::string& uniform, const Eigen::Vector2f& v) const;
  void set(const std::string& uniform, const Eigen::Vector3f& v) const;
  void set(const std::string& uniform, const Eigen::Vector4f& v) const;
  void set(const std::string& uniform, const Eigen::Matrix3f& m) const;
  void set(const std::string& uniform, const Eigen::Matrix4f& m) const;

 private:
  std::string name_;
  unsigned int program_ = 0;
  mutable std::unordered_map<std::string, int> locations_;
};

// Compiles one stage; throws mugen::Error("shader '<name>' (<stage>)", log + quoted line).
// `stage` is the GL enum (GL_VERTEX_SHADER ...). Returns the shader object.
unsigned int compileShader(const std::string& name, unsigned int stage, const std::string& source);

}  // namespace mugen::gl
