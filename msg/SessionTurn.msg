# One turn of the node's mission session, recorded so that replay makes every decision again
# (which jobs were posted, which plans published and numbered, when the world state was
# written). It lives in recordings only; the node does not publish it.
# The turn's time on the node's monotonic clock, since its session started (ns).
uint64 time_ns
# Its inputs in order, one letter each: m = the next recorded report, UAV state or battery
# state (in recording order); s = parameters set at run time; r = a ~/replan request;
# c = a ~/clear request; p = a plan the planner finished; a ~/change_state request for
# C = configure, U = cleanup, A = activate, D = deactivate, S = shutdown, X = no transition.
string inputs
# Its effects in order, one letter each (log lines left out): a = a service answered; j = a
# job posted to the planner; w = the world state written; p = a plan published; l = a
# lifecycle transition event published.
string effects
# The parameters of the turn, as JSON: in the first turn and in every turn that set some;
# empty otherwise (the previous ones hold).
string params
# The first turn only: the parameters the session was started with, as JSON.
string session_params
# The first turn only: the world state the session restored at start, as JSON; empty: none.
string restored
