#include "job_state.h"

namespace tessera {

const char* jobStateName(JobState s) {
  switch (s) {
    case JobState::Queued: return "queued";
    case JobState::Running: return "running";
    case JobState::Done: return "done";
    case JobState::Failed: return "failed";
    default: return "canceled";
  }
}

bool isTerminal(JobState s) { return s == JobState::Done || s == JobState::Failed || s == JobState::Canceled; }

bool canTransition(JobState from, JobState to) {
  switch (from) {
    case JobState::Queued: return to != JobState::Queued;
    case JobState::Running: return isTerminal(to);
    default: return false;
  }
}

}  // namespace tessera
