// The job state table (docs/architecture.md, "Job states").
#include "jobs/job_state.h"

#include <gtest/gtest.h>

namespace tessera {
namespace {

constexpr JobState kAll[] = {JobState::Queued, JobState::Running, JobState::Done, JobState::Failed, JobState::Canceled};

TEST(JobState, AQueuedJobRunsOrEnds) {
  EXPECT_TRUE(canTransition(JobState::Queued, JobState::Running));
  EXPECT_TRUE(canTransition(JobState::Queued, JobState::Canceled));
  EXPECT_TRUE(canTransition(JobState::Queued, JobState::Failed));
  EXPECT_TRUE(canTransition(JobState::Queued, JobState::Done));
  EXPECT_FALSE(canTransition(JobState::Queued, JobState::Queued));
}

TEST(JobState, ARunningJobOnlyEnds) {
  EXPECT_TRUE(canTransition(JobState::Running, JobState::Done));
  EXPECT_TRUE(canTransition(JobState::Running, JobState::Failed));
  EXPECT_TRUE(canTransition(JobState::Running, JobState::Canceled));
  EXPECT_FALSE(canTransition(JobState::Running, JobState::Queued));
  EXPECT_FALSE(canTransition(JobState::Running, JobState::Running));
}

TEST(JobState, AnEndedJobNeverChanges) {
  for (JobState from : {JobState::Done, JobState::Failed, JobState::Canceled}) {
    EXPECT_TRUE(isTerminal(from));
    for (JobState to : kAll) EXPECT_FALSE(canTransition(from, to)) << jobStateName(from) << " -> " << jobStateName(to);
  }
}

TEST(JobState, NamesAreTheApis) {
  EXPECT_STREQ(jobStateName(JobState::Queued), "queued");
  EXPECT_STREQ(jobStateName(JobState::Running), "running");
  EXPECT_STREQ(jobStateName(JobState::Done), "done");
  EXPECT_STREQ(jobStateName(JobState::Failed), "failed");
  EXPECT_STREQ(jobStateName(JobState::Canceled), "canceled");
}

}  // namespace
}  // namespace tessera
