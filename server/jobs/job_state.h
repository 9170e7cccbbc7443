#pragma once
// A job's life: queued -> running -> done | failed | canceled. Every change of
// a live job's state goes through Scheduler::transitionLocked, which asks
// canTransition first; the table is docs/architecture.md's "Job states".
namespace tessera {

enum class JobState { Queued, Running, Done, Failed, Canceled };

const char* jobStateName(JobState s);
bool isTerminal(JobState s);
// Within one server run. A queued job can end without running: canceled, or
// failed (a worker refused a task of it before the first dispatch was
// recorded, or its checkpoint cannot be read back), or done (it was complete
// on disk when the server started). Ended jobs never change again. A running
// job becomes queued only across a restart, which reads state.json rather
// than transitioning.
bool canTransition(JobState from, JobState to);

}  // namespace tessera
