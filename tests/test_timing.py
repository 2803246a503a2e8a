"""lowdisc.timing, the one way the study and the benchmarks time things: what the clock
covers, that the warm-up stays out of the median, and how paired rounds are ordered and
compared. Fake clocks and fake timers of known cost only: real wall times are
measurements, not something to assert."""

import itertools

import pytest

from lowdisc import timing, tracing


def ticking_clock(events):
    """A clock that reads 0, 1, 2, ... and logs each reading in ``events``."""
    counter = itertools.count()

    def clock():
        t = next(counter)
        events.append(("clock", t))
        return float(t)
    return clock


def costed(costs):
    """A fake timer: each call runs ``run()`` and takes the next of ``costs`` seconds."""
    costs = iter(costs)

    def timer(run):
        return run(), next(costs)
    return timer


def test_time_host_times_the_call_and_returns_its_value():
    events = []
    value, seconds = timing.time_host(lambda: events.append("run") or 42,
                                      clock=ticking_clock(events))
    assert value == 42 and seconds == 1.0
    assert events == [("clock", 0), "run", ("clock", 1)]


def kernel_probe(events, made):
    """(run, clock) for time_kernel: ``run`` makes an unevaluated Dr.Jit array (noting
    whether it runs inside render_guard); each clock reading notes whether the array is
    evaluated yet."""
    dr = pytest.importorskip("drjit")
    from drjit.llvm import Float

    def run():
        events.append(("run", tracing.guarded()))
        made.append(dr.arange(Float, 1000) * 2.0)
        return made[-1]

    def clock():
        events.append(("clock", bool(made) and made[-1].state == dr.VarState.Evaluated))
        return float(len(events))
    return run, clock


def test_time_kernel_times_the_call_to_the_end_of_its_kernel_inside_the_guard():
    events, made = [], []
    run, clock = kernel_probe(events, made)
    value, seconds = timing.time_kernel(run, clock=clock)
    # started before the call, stopped once its value was evaluated; traced in the guard
    assert events == [("clock", False), ("run", True), ("clock", True)]
    assert value is made[0] and seconds == 2.0
    assert not tracing.guarded()


def test_time_kernel_can_leave_the_trace_out():
    events, made = [], []
    run, clock = kernel_probe(events, made)
    value, seconds = timing.time_kernel(run, trace_timed=False, clock=clock)
    # traced (in the guard) before the clock started; only the kernel is timed
    assert events == [("run", True), ("clock", False), ("clock", True)]
    assert value is made[0] and seconds == 1.0


def test_repeat_leaves_the_warm_up_out_of_the_median():
    calls = []
    series = timing.repeat(lambda: calls.append(1), 3, timer=costed([10.0, 1.0, 3.0, 2.0]))
    assert len(calls) == 4                       # one warm-up + 3 repeats
    assert series.times == [1.0, 3.0, 2.0] and series.repeats == 3
    assert series.median == 2.0                  # 2.5 if the warm-up were counted
    assert series.warmup_s == 10.0 and series.compile_s == 8.0


def test_repeat_without_warm_up_times_every_call():
    series = timing.repeat(lambda: None, 4, warmup=False, timer=costed([5.0, 1.0, 2.0, 9.0]))
    assert series.times == [5.0, 1.0, 2.0, 9.0] and series.median == 3.5
    assert series.warmup_s is None and series.compile_s is None


def test_compile_time_is_never_negative():
    series = timing.repeat(lambda: None, 2, timer=costed([1.0, 2.0, 4.0]))
    assert series.compile_s == 0.0               # a warm-up from the cache, faster than a call


def test_series_fields_are_the_study_rows():
    series = timing.repeat(lambda: None, 3, timer=costed([7.0, 1.0, 2.0, 3.0]))
    assert series.fields() == {"time_median_s": 2.0, "time_repeats": 3, "warmup_s": 7.0,
                               "compile_s": 5.0}


def test_top_up_times_numbered_calls_until_there_are_repeats():
    series = timing.Series(costed([1.0] * 10))
    series.warm_up(lambda: None)
    for seed in (0, 1):
        series.time(lambda: seed)
    seen = []
    series.top_up(seen.append, 5)
    assert seen == [0, 1, 2] and series.repeats == 5
    series.top_up(seen.append, 3)                # already enough: nothing more
    assert seen == [0, 1, 2] and series.repeats == 5


def load_timer(cost, load):
    """A fake timer for ``interleaved``: calls return (configuration, seed); a call costs
    its configuration's ``cost`` times the machine's ``load`` in that round (seed)."""
    log = []

    def timer(run):
        k, seed = run()
        log.append((k, seed))
        return (k, seed), cost[k] * load.get(seed, 1.0)
    return timer, log


def configurations(n):
    return [lambda seed, k=k: (k, seed) for k in range(n)]


def test_rounds_visit_every_configuration_once_per_round_after_the_warm_ups():
    timer, log = load_timer([1.0] * 4, {})
    rounds = timing.interleaved(configurations(4), 6, warmup_seed=1000, timer=timer)
    assert log[:4] == [(k, 1000) for k in range(4)]          # warm-ups, in the given order
    for r in range(6):
        visited = log[4 + 4 * r: 8 + 4 * r]
        assert sorted(k for k, _ in visited) == [0, 1, 2, 3]
        assert {seed for _, seed in visited} == {r}          # round r calls with seed r
        assert [k for k, _ in visited] == rounds.orders[r]
    assert all(s.repeats == 6 for s in rounds.series)
    assert rounds.warmup_values == [(k, 1000) for k in range(4)]


def test_round_order_is_seeded_and_changes_between_rounds():
    def orders(seed):
        return timing.interleaved(configurations(5), 8, warmup_seed=None, order_seed=seed,
                                  timer=load_timer([1.0] * 5, {})[0]).orders
    assert orders(1997) == orders(1997)                      # a rerun visits them alike
    assert orders(1997) != orders(7)
    assert len({tuple(o) for o in orders(1997)}) > 1         # not one order every round


def test_no_warm_up_when_there_is_no_warm_up_seed():
    timer, log = load_timer([1.0, 1.0], {})
    rounds = timing.interleaved(configurations(2), 3, warmup_seed=None, timer=timer)
    assert len(log) == 6 and all(s.warmup_s is None for s in rounds.series)


def test_paired_ratio_cancels_a_slow_round():
    # configuration 1 costs twice configuration 0; round 2 runs on a loaded machine
    timer, _ = load_timer([1.0, 2.0, 3.0], {2: 50.0})
    rounds = timing.interleaved(configurations(3), 5, warmup_seed=99, timer=timer)
    assert rounds.ratios(1, 0) == [2.0] * 5
    assert rounds.paired_ratio(1, 0) == 2.0 and rounds.paired_ratio(2, 0) == 3.0


def test_ratio_is_taken_within_a_round():
    rounds = timing.Rounds([timing.Series(times=[1.0, 4.0, 2.0]),
                            timing.Series(times=[8.0, 4.0, 2.0])], [], [])
    assert rounds.ratios(1, 0) == [8.0, 1.0, 1.0]
    assert rounds.paired_ratio(1, 0) == 1.0
    assert rounds.ratio_of_medians(1, 0) == 2.0              # what pairing by round avoids


def test_values_of_timed_calls_are_kept_only_when_asked():
    timer, _ = load_timer([1.0, 1.0], {})
    assert timing.interleaved(configurations(2), 2, warmup_seed=0, timer=timer).values is None
    timer, _ = load_timer([1.0, 1.0], {})
    kept = timing.interleaved(configurations(2), 2, warmup_seed=0, timer=timer,
                              keep_values=True)
    assert kept.values == [[(0, 0), (0, 1)], [(1, 0), (1, 1)]]
