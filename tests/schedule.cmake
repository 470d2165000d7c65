# Included by CTest after the discovered tests (tests/CMakeLists.txt, TEST_INCLUDE_FILES).
#
# PipelineIntegration's cases share one run of tools/demo.sh (about 3 minutes on 2 cores; the
# first case to take the lock runs it, the others reuse its output). Without scheduling, a fresh
# build tree (no cost history, as in CI) runs them last, so one core spends those minutes alone,
# and two cases started together leave one core waiting on the lock. Making one case the fixture
# that the others require, and the most expensive test, starts the pipeline first while the other
# core works through the rest of the suite.
set(_setup PipelineIntegration.GraphIsStronglyConnectedWithEnoughTransitionableFrames)
set_tests_properties(${_setup} PROPERTIES FIXTURES_SETUP mugen_pipeline COST 100000)
set_tests_properties(
  PipelineIntegration.EveryTransitionClipIsClosedWholeAndJoinsItsEnds
  PipelineIntegration.HeadlessPlaybackShowsTheAvatar
  PipelineIntegration.InteractiveWaitsMatchTheGraphOnTheRealGraph
  PROPERTIES FIXTURES_REQUIRED mugen_pipeline)
