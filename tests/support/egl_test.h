// Test fixture with a current EGL offscreen context; the test is skipped where none can be made
// (no GPU driver).
#pragma once

#include <gtest/gtest.h>

#include <memory>

#include "core/error.h"
#include "core/gl/context.h"

namespace mugen::test {

struct EglTest : ::testing::Test {
  void SetUp() override {
    try {
      ctx = std::make_unique<gl::EglOffscreenContext>();
    } catch (const Error& e) {
      GTEST_SKIP() << "no EGL context: " << e.what();
    }
    ctx->makeCurrent();
  }
  std::unique_ptr<gl::EglOffscreenContext> ctx;
};

}  // namespace mugen::test
