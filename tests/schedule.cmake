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

# The tests that run Aravis fake cameras give the fakes' threads and the recorder's grab threads
# realtime priority where permitted, as the daemon does on a real studio machine, so a busy host
# delays them no more than hardware would be. Two such tests at once on 2 cores compete at that
# priority: the eight fake GigE cameras poll for triggers at priority 30 and, beside them, another
# test's fake camera (priority 20) was late by a whole frame period and skipped a frame. One
# studio machine runs one capture daemon; the tests take turns.
set_tests_properties(
  AravisFake.RecordsStampedFramesInSync
  AravisFake.StampedFramesCarryTheirExposureTime
  CaptureDaemon.ServesTakesAndSurvivesKill9WithRecover
  CaptureDaemon.WriteFailureEndsTheTakeAndStatusShowsTheError
  CaptureDaemon.HostileClientsNeitherCrashItNorStopTheTake
  CaptureRecord.WriteFailureEndsTheTakeCleanly
  CaptureRecord.BadConfigAndMissingCameraGiveClearErrors
  CaptureGigEIntegration.EightCamerasSoftwareTriggerEverySetCompleteAndExact
  CaptureMonitor.HeadlessBesideATakeShowsTilesAndTheHullAndTheTakeLosesNothing
  PROPERTIES RESOURCE_LOCK mugen_realtime_cameras)

# The Slurm tests each start a one-node cluster of two CPUs on this host: one at a time, so that
# two clusters do not share the same cores.
set_tests_properties(
  ClusterSubmitIntegration.ClipsAndGraphEqualALocalRun
  ClusterSubmitIntegration.ResumeSendsOnlyTheCancelledTask
  ClusterSubmitIntegration.FailedTaskNamesTakeFrameAndLogAndNoMergeRuns
  PROPERTIES RESOURCE_LOCK slurm_cluster)
