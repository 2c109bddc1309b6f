"""How a mission goes, judged from the graph's status topics (no rclpy: the monitor node feeds it
messages, the report reads its records).

The mission's goals are sent one after another, each once the one before is reached, refused,
or braked short of; its scripted events fall due at their times after the first goal. A goal
from any node replaces the one in flight once the planner takes it; a refused goal replaces
nothing, and the mission ends on the outcome of the last goal accepted. Every message is checked
before it is trusted: one that makes no sense is noted in `ignored` and changes nothing.
"""
from __future__ import annotations

import collections
import enum
import math
import typing

import numpy as np
from quad_msgs.msg import ControlStatus, PlannerStatus, SimStatus, TrajectoryStatus

from quad_bringup.mission.flight_log import EventRecord, GoalRecord, Outcome, ReplanRecord
from quad_bringup.mission.monitor_criteria import SettleCriteria
from quad_common.flown import FlownSchedule
from quad_world.updates import WorldEvent, in_time_order

TRIGGERS = {PlannerStatus.TRIGGER_GOAL: 'goal', PlannerStatus.TRIGGER_MAP: 'map',
            PlannerStatus.TRIGGER_RETRY: 'retry', PlannerStatus.TRIGGER_SERVICE: 'service'}
KINDS = {TrajectoryStatus.KIND_PLAN: 'plan', TrajectoryStatus.KIND_HOLD: 'hold',
         TrajectoryStatus.KIND_STOP: 'stop'}
IGNORED_KEPT = 100  # ignored messages listed in the report (the count goes on)
FAILSAFE_STAGES = {SimStatus.FAILSAFE_LEVELLING: 'levelling',
                   SimStatus.FAILSAFE_MOTORS_STOPPED: 'motors_stopped'}


class Phase(enum.Enum):
    STARTING = 'starting nodes'
    WAITING_FOR_GOAL = 'waiting for a goal'
    PLANNING = 'planning'
    FLYING = 'flying'
    SETTLING = 'settling at the goal'
    BRAKING = 'no path: braking to a hover'
    HOVERING = 'no path: hovering'
    SUCCEEDED = 'reached the goal'
    FAILED = 'failed'


def _stamp_ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _position(point) -> np.ndarray:
    return np.array([point.x, point.y, point.z], dtype=np.float64)


class MissionProgress:
    """The goals, events, replans and trajectories of one mission, and its phase."""

    def __init__(self, goals=(), events: typing.Sequence[WorldEvent] = (),
                 criteria: SettleCriteria = SettleCriteria(), wait_for_goal: bool = False,
                 planning_timeout_s: float = 30.0):
        self.criteria = criteria
        self.wait_for_goal = wait_for_goal
        self.planning_timeout_s = planning_timeout_s
        self.queue = collections.deque(np.asarray(g, dtype=np.float64) for g in goals)
        self.goals: list = []        # GoalRecord, in the order sent or seen
        self.current = None          # the GoalRecord the vehicle flies
        self._previous = None        # the one it replaced, back in force if the new one fails
        self.scripted = [(EventRecord(e.index, e.time_s, e.describe()), e)
                         for e in in_time_order(events)]
        self._due = 0                # scripted events published so far
        self._unconfirmed = collections.deque()  # events whose update the planner has not
        self._world_version = 0                  # answered; the planner's update count
        self.replans: list = []      # ReplanRecord
        self.flown = FlownSchedule()  # every trajectory in force, as the controller flew it
        self.received: set = set()  # stamps [ns] of the trajectories that came
        self.first_goal_ns = None    # [ns] sim time of the first goal: the events' origin
        self.last_update_wall = None  # [s] wall time the last world update was published
        self.plan_status = self.trajectory_status = None  # the last successful ones
        self.ignored: list = []
        self.ignored_count = 0
        self.phase = Phase.STARTING
        self.failure = ''
        self.crashed = False
        self._settled_since_ns = None
        self.planning = False        # the planner said PLANNING and has not answered yet
        self.failsafe: list = []     # the vehicle failsafe's stages: {stage, from, until, ...}

    # -- what quad-fly sends ------------------------------------------------------------------

    @property
    def events(self) -> list:
        return [record for record, _ in self.scripted]

    def next_goal(self, now_ns: int, wall_s: float):
        """The next mission goal to publish now, or None; called when the one before is done."""
        if not self.queue:
            return None
        record = self._record(self.queue.popleft(), 'mission', now_ns, wall_s)
        self.phase = Phase.PLANNING
        return record.position

    def due_events(self, now_ns: int, wall_s: float) -> list:
        """The scripted events due at `now_ns` (their time after the first goal), in order;
        each is marked published, and its goal recorded as sent."""
        if self.first_goal_ns is None:
            return []
        due = []
        while (self._due < len(self.scripted)
               and self.first_goal_ns + round(self.scripted[self._due][1].time_s * 1e9)
               <= now_ns):
            record, event = self.scripted[self._due]
            self._due += 1
            record.published_ns = now_ns
            record.outcome = 'published'
            if event.update(now_ns) is not None:
                self._unconfirmed.append(record)
                self.last_update_wall = wall_s
            if event.goal is not None:
                self._record(np.array(event.goal), 'event', now_ns, wall_s)
            due.append(event)
        return due

    def _record(self, position, source: str, now_ns: int, wall_s: float) -> GoalRecord:
        record = GoalRecord(np.asarray(position, dtype=np.float64), source, now_ns, wall_s)
        self.goals.append(record)
        if self.first_goal_ns is None:
            self.first_goal_ns = now_ns
        return record

    # -- what the graph says ----------------------------------------------------------------

    def ignore(self, what: str) -> None:
        self.ignored_count += 1
        if len(self.ignored) < IGNORED_KEPT:
            self.ignored.append(what)

    def on_sim_status(self, msg) -> None:
        self._follow_failsafe(msg)
        if msg.state == SimStatus.CRASHED and not self.finished:
            self.crashed = True
            self._fail(f'the vehicle crashed: {msg.message}')

    def _follow_failsafe(self, msg) -> None:
        """Each stage of the vehicle's failsafe (real time, commands stopped), from when to when
        in sim time, as /sim/status tells it on every change."""
        stage = FAILSAFE_STAGES.get(msg.failsafe)
        last = self.failsafe[-1] if self.failsafe else None
        open_stage = last['stage'] if last is not None and last['until_time_s'] is None else None
        if stage == open_stage:
            return
        now_s = float(msg.sim_time_s)
        if open_stage is not None:
            last['until_time_s'] = now_s
        if stage is not None:
            self.failsafe.append({'stage': stage, 'from_time_s': now_s, 'until_time_s': None,
                                  'command_age_s': float(msg.command_age_s),
                                  'message': msg.message})

    def on_planner_status(self, msg, now_ns: int, wall_s: float) -> None:
        self._confirm_updates(msg)
        if msg.trigger == PlannerStatus.TRIGGER_SERVICE or msg.state in (
                PlannerStatus.IDLE, PlannerStatus.UPDATED):
            return
        if msg.error_code == PlannerStatus.ERROR_INVALID_UPDATE:
            return
        if msg.state == PlannerStatus.FAILED and msg.error_code == PlannerStatus.ERROR_LATE:
            self._mark_replan(_stamp_ns(msg.switch_time), f'late: {msg.message}')
            return
        self.planning = msg.state == PlannerStatus.PLANNING
        goal = _position(msg.goal)
        record = self.current
        if msg.trigger == PlannerStatus.TRIGGER_GOAL:
            record = self._goal_answered(goal, now_ns, wall_s)
        if msg.state == PlannerStatus.PLANNING or record is None:
            return
        if msg.state == PlannerStatus.SUCCEEDED:
            self.plan_status = msg
            self._planned(record, msg, now_ns, wall_s)
        elif msg.state == PlannerStatus.BLOCKED:
            self._blocked(record, msg, now_ns, wall_s)
        elif msg.state == PlannerStatus.FAILED and msg.trigger == PlannerStatus.TRIGGER_GOAL:
            if record.outcome is Outcome.PENDING:
                record.outcome, record.reason = Outcome.REFUSED, f'planner: {msg.message}'

    def _confirm_updates(self, msg) -> None:
        """Scripted updates the planner answered: applied as its world_version counts them, or
        refused (ERROR_INVALID_UPDATE), in the order they were published."""
        if msg.error_code == PlannerStatus.ERROR_INVALID_UPDATE:
            if self._unconfirmed:
                self._unconfirmed.popleft().outcome = f'refused: {msg.message}'
            return
        while msg.world_version > self._world_version:
            self._world_version += 1
            if self._unconfirmed:
                self._unconfirmed.popleft().outcome = 'applied'

    def _goal_answered(self, goal, now_ns: int, wall_s: float) -> GoalRecord:
        """The record of the goal the planner answers (a goal trigger answers a goal message):
        one sent and not yet answered, else a goal another node published, even one equal to
        the current goal (the planner plans it again)."""
        for record in reversed(self.goals):
            if record.outcome is Outcome.PENDING and record.matches(goal):
                return record
        return self._record(goal, 'graph', now_ns, wall_s)

    def _planned(self, record: GoalRecord, msg, now_ns: int, wall_s: float) -> None:
        switch_ns = _stamp_ns(msg.switch_time)
        trigger = TRIGGERS.get(msg.trigger, str(msg.trigger))
        origin_wall, attempt = self._trigger_origin(record, msg, trigger, wall_s)
        replan = self._replan(switch_ns)
        if replan is None:
            trigger_ns = record.sent_ns if trigger == 'goal' and record.sent_ns else now_ns
            replan = ReplanRecord(trigger, trigger_ns, origin_wall, switch_ns, attempt, wall_s)
            self.replans.append(replan)
        replan.search_s = float(msg.search_time_s + msg.pruning_time_s)
        if msg.start_adjusted:
            replan.start_adjustment_m = float(msg.start_adjustment_m)
        if record is not self.current:
            self._take_over(record, switch_ns)
        elif record.outcome in (Outcome.BLOCKED, Outcome.REACHED, Outcome.FAILED):
            record.outcome, record.reason = Outcome.FLYING, ''   # a path again: flown again
        self._settled_since_ns = None
        if not self.finished:
            self.phase = Phase.PLANNING

    def _trigger_origin(self, record: GoalRecord, msg, trigger: str, wall_s: float):
        """(wall time [s] of the event behind a plan, attempt number): a goal's sending, the
        world update's publication, or for a retry the first attempt's trigger."""
        if trigger == 'goal':
            return (record.sent_wall_s if record.sent_wall_s is not None else wall_s), 1
        if trigger == 'retry' and self.replans:
            last = self.replans[-1]
            return last.trigger_wall_s, last.attempt + 1
        return (self.last_update_wall if self.last_update_wall is not None else wall_s), 1

    def _take_over(self, record: GoalRecord, switch_ns: int) -> None:
        previous = self.current
        if previous is not None and previous.outcome in (Outcome.FLYING, Outcome.BLOCKED):
            previous.outcome, previous.reason = Outcome.REPLACED, 'a newer goal took over'
        self._previous, self.current = previous, record
        record.outcome, record.switch_ns = Outcome.FLYING, switch_ns

    def _blocked(self, record: GoalRecord, msg, now_ns: int, wall_s: float) -> None:
        switch_ns = _stamp_ns(msg.switch_time)
        if self._replan(switch_ns) is None:
            origin = self.last_update_wall if self.last_update_wall is not None else wall_s
            self.replans.append(ReplanRecord('map', now_ns, origin, switch_ns,
                                             answered_wall_s=wall_s, outcome='stop'))
        record.outcome, record.reason = Outcome.BLOCKED, msg.message
        record.hovering = False  # a new stop: hovering again once it has ended
        self._settled_since_ns = None
        if not self.finished:
            self.phase = Phase.BRAKING

    def on_trajectory_status(self, msg) -> None:
        switch_ns = _stamp_ns(msg.switch_time)
        replan = self._replan(switch_ns)
        if msg.state == TrajectoryStatus.SUCCEEDED:
            self.trajectory_status = msg
            if replan is not None:
                replan.build_s = float(msg.min_snap_time_s + msg.time_optimization_time_s
                                       + msg.feasibility_time_s + msg.repair_time_s)
                replan.kind = KINDS.get(msg.kind, str(msg.kind))
        elif msg.state == TrajectoryStatus.FAILED:
            late = msg.error_code == TrajectoryStatus.ERROR_LATE
            self._mark_replan(switch_ns, f'{"late" if late else "failed"}: {msg.message}')
            record = self.current
            if record is None or late:
                return
            if record.switch_ns == switch_ns:
                self._unfit(record, msg.message)
            elif replan is not None and replan.trigger == 'retry':
                # The planner's last try for the goal in flight (after a stop, from rest)
                # cannot be flown either: nothing more will come for it.
                record.outcome, record.reason = Outcome.FAILED, f'trajectory server: {msg.message}'
                if not self.wait_for_goal:
                    self._fail(f'goal {record.describe()} cannot be flown: {msg.message}')

    def _unfit(self, record: GoalRecord, why: str) -> None:
        """The trajectory server could not fly a new goal: the one before goes on."""
        record.outcome, record.reason = Outcome.REFUSED, f'trajectory server: {why}'
        self.current, previous = self._previous, self._previous
        self._previous = None
        if previous is not None and previous.outcome is Outcome.REPLACED:
            previous.outcome, previous.reason = Outcome.FLYING, ''

    def _replan(self, switch_ns: int):
        for replan in reversed(self.replans):
            if replan.switch_ns == switch_ns:
                return replan
        return None

    def _mark_replan(self, switch_ns: int, outcome: str) -> None:
        replan = self._replan(switch_ns)
        if replan is not None and replan.in_force_wall_s is None:
            replan.outcome = outcome

    def on_trajectory(self, msg) -> None:
        """A /trajectory message; TrajectoryMessageError for a malformed one."""
        self.received.add(self.flown.add(msg))

    def on_control_status(self, msg, wall_s: float) -> None:
        if msg.state == ControlStatus.FAULT and not self.finished:
            self._fail(f'the controller refuses to fly: {msg.message}')
            return
        dropped = self.flown.follow(msg)
        for stamp in {_stamp_ns(msg.accepted_stamp), _stamp_ns(msg.trajectory_stamp)} - {0}:
            replan = self._replan(stamp)
            if replan is not None and replan.in_force_wall_s is None:
                replan.in_force_wall_s = wall_s
                replan.outcome = 'in force' if replan.outcome == 'planned' else replan.outcome
        if dropped is not None:
            replan = self._replan(dropped)
            if replan is not None:
                replan.in_force_wall_s = None
                replan.outcome = f'dropped: {msg.message}'

    # -- judging the flight -----------------------------------------------------------------

    @property
    def finished(self) -> bool:
        return self.phase in (Phase.SUCCEEDED, Phase.FAILED)

    def fail(self, reason: str) -> None:
        self.phase, self.failure = Phase.FAILED, reason

    _fail = fail

    def judge(self, now_ns: int, position, velocity) -> None:
        """Follow the vehicle (ground truth at sim time `now_ns`) along what is in force."""
        record = self.current
        active = (Outcome.FLYING, Outcome.BLOCKED)
        if self.finished or record is None or record.outcome not in active:
            return
        latest = self.flown.schedule.latest
        if latest is None or (latest.stamp_ns < record.switch_ns
                              and record.outcome is Outcome.FLYING):
            return  # its trajectory has not come yet
        blocked = record.outcome is Outcome.BLOCKED
        if now_ns < latest.end_time * 1e9:
            self.phase = Phase.BRAKING if blocked else (
                Phase.FLYING if now_ns >= latest.start_time * 1e9 else Phase.PLANNING)
            return
        self.phase = Phase.HOVERING if blocked else Phase.SETTLING
        here = blocked or math.dist(position, record.position) <= self.criteria.goal_tolerance_m
        still = math.hypot(*velocity) <= self.criteria.speed_tolerance_mps
        if not (here and still):
            self._settled_since_ns = None
            if now_ns - latest.end_time * 1e9 > self.criteria.settle_timeout_s * 1e9:
                self._not_settled(record, position)
            return
        if self._settled_since_ns is None:
            self._settled_since_ns = now_ns
        if now_ns - self._settled_since_ns >= self.criteria.settle_time_s * 1e9:
            self._settled(record, now_ns)

    def _not_settled(self, record: GoalRecord, position) -> None:
        what = ('come to a hover' if record.outcome is Outcome.BLOCKED
                else f'settle within {self.criteria.goal_tolerance_m:g} m of the goal')
        reason = (f'did not {what} {self.criteria.settle_timeout_s:g} s after the trajectory '
                  f'ended (distance {math.dist(position, record.position):.3f} m)')
        record.outcome, record.reason = Outcome.FAILED, reason
        if not self.wait_for_goal:
            self._fail(reason)

    def _settled(self, record: GoalRecord, now_ns: int) -> None:
        if record.outcome is Outcome.FLYING:
            record.outcome, record.reached_ns = Outcome.REACHED, now_ns
        else:
            record.hovering = True
        self._settled_since_ns = None

    def goal_done(self) -> bool:
        """Whether the mission may send its next goal: nothing is in flight or on its way, and
        the planner has answered every update quad-fly published."""
        if (self.planning or self._unconfirmed
                or any(r.outcome is Outcome.PENDING for r in self.goals)):
            return False
        record = self.current
        return record is None or record.outcome in (Outcome.REACHED, Outcome.FAILED) or (
            record.outcome is Outcome.BLOCKED and record.hovering)

    def conclude(self) -> None:
        """End the mission when nothing more will come: no goal queued, no event to come (a
        blocked goal waits for any event, which may free its path), and none in flight."""
        if self.finished or self.wait_for_goal or self.queue or not self.goal_done():
            return
        upcoming = self.scripted[self._due:]
        if any(event.goal is not None for _, event in upcoming):
            self.phase = Phase.WAITING_FOR_GOAL
            return
        if self.current is not None and self.current.outcome is Outcome.BLOCKED and upcoming:
            return
        self.end_on_final_goal()

    def end_on_final_goal(self) -> None:
        """SUCCEEDED when the final goal was reached, else FAILED saying what became of it."""
        final = self.final_goal()
        if final is not None and final.outcome is Outcome.REACHED:
            self.phase = Phase.SUCCEEDED
        elif final is None:
            self._fail('no goal was flown')
        else:
            self._fail(f'goal {final.describe()} {final.outcome.value}'
                       + (f': {final.reason}' if final.reason else ''))

    def interrupt(self) -> bool:
        """Ctrl-C: with --wait-for-goal the session ends on its final goal's outcome once that
        goal is settled one way or the other (True: so it did); else the flight is cut short."""
        final = self.final_goal()
        if (self.wait_for_goal and final is not None and not self.finished
                and final.outcome not in (Outcome.PENDING, Outcome.FLYING)):
            self.end_on_final_goal()
            return True
        if not self.finished or self.wait_for_goal:
            self.fail('interrupted')
        return False

    def final_goal(self) -> typing.Optional[GoalRecord]:
        """The goal the mission ends on: the last goal accepted. A refused goal (a mission goal,
        an event's or another node's) never replaced the goal in force, so it changes nothing;
        it is listed in the report. When every goal was refused, the last one (the mission
        failed on it)."""
        accepted = [record for record in self.goals if record.outcome is not Outcome.REFUSED]
        if accepted:
            return accepted[-1]
        return self.goals[-1] if self.goals else None

    def unanswered_goals(self, wall_s: float) -> list:
        """The goals quad-fly sent that the planner never answered (it died planning them),
        to send again to the new planner: none of them is in force. Their planning timeout
        starts again at `wall_s`."""
        goals = [record for record in self.goals
                 if record.outcome is Outcome.PENDING and record.source in ('mission', 'event')]
        for record in goals:
            record.sent_wall_s = wall_s
        self.planning = False  # the planner that said PLANNING is gone
        return goals

    def refused_goals(self) -> list:
        """The goals the graph refused, in the order they were sent or seen."""
        return [record for record in self.goals if record.outcome is Outcome.REFUSED]

    def overdue(self, wall_s: float) -> str:
        """Why the graph is stuck ('' when it is not): a goal or a plan unanswered too long."""
        limit = self.planning_timeout_s
        for record in self.goals:
            if (record.outcome is Outcome.PENDING and record.sent_wall_s is not None
                    and wall_s - record.sent_wall_s > limit):
                return (f'the planner did not answer the goal {record.describe()} within '
                        f'{limit:g} s')
        for replan in self.replans[-3:]:
            if (replan.outcome in ('planned', 'stop') and replan.build_s is None
                    and replan.switch_ns not in self.received
                    and wall_s - replan.answered_wall_s > limit):
                return (f'no trajectory came within {limit:g} s for the plan switching at '
                        f'{replan.switch_ns * 1e-9:.3f} s')
        return ''
