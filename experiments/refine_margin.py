"""What widens the refined agent's cages? Diagnostics, and the rules that they led to.

The refined agent (:class:`agents.scorer.checked.CheckedScorerAgent`) misses the scorer
target's margin ratio (0.8 to the privileged robust oracle; 0.71-0.74 on test, the depth
oracle 0.75). This runs, on validation episodes only (never the test set), the privileged
robust oracle (the ratio's reference) and other rows, and tabulates per set the success, the
margin ratio (:func:`agents.evaluation.summarise`: the mean per-episode ratio of Exp. (5)
margins on the episodes that both the row and the reference cage), the mean margin of the
successes and the median latency. The agents use the committed seed-0 models
(``models/scorer/seed0.pt``, ``models/actor/seed0.pt``), on
``agents.scorer.train.Validation``'s three sets (the train families, ``edge``, ``beyond``).

**The diagnostic** (``--only diagnostic``, ``object_seed=1``, ``results/refine_margin.md``,
:data:`ROWS`). The refinement stops once its best survivor holds on all 64 draws at 2 mm on
the perceived outline (``refine_until="best"``), so it might stop at a cage just wide enough
for those draws. It does not: refining until every survivor holds moves the margin ratio by
under 0.005 (0.696 / 0.697 / 0.708 to 0.699 / 0.701 / 0.707), and draws at 3 mm lower it
and cost 3.5 to 10 points of success. What moved it was the tie-break: the check scores its
candidates on 16 draws, so several often hold on all of them, and the tie went to the
scorer's probability. Sending ties first to the larger Exp. (5) margin on the perceived
outline (``tie_break="margin"``, in the check and among the refinement's equal survivors)
gave margin ratios 0.766 / 0.740 / 0.729 and success 0.975 / 0.955 / 0.800 against 0.980 /
0.945 / 0.775, at the same latency; the depth oracle 0.776 / 0.770 / 0.768 (rerun after the
best-first fix below, the file's figures: the tie-break 0.737 / 0.732 / 0.718 at 0.980 /
0.955 / 0.800, the defaults then 0.699 / 0.701 / 0.707 at 0.985 / 0.945 / 0.775; the rows
that refine until every survivor holds do not change). Those episodes
chose the question, so they cannot answer it. Two rows added after the rule's run, to ask
whether more equally robust survivors give the margin more to choose among (they choose
nothing): refining until every survivor holds, ties to the margin, 0.754 / 0.754 / 0.728
(no gain on the mean); from 8 elites instead of 4, 0.788 / 0.776 / 0.751 (+0.027 on the
mean) at success 0.980 / 0.960 / 0.780 (-4 episodes on beyond) and twice the latency (114
against 59 ms).

**The rule, fixed before its run** (``--only rule --object-seed 6``,
``results/refine_margin_object_seed6.md``, :data:`RULE_ROWS`; catalogue seed 6 was never
drawn before; 200 episodes per set). The margin tie-break replaces the score tie-break as the
checked agent's default (:data:`agents.scorer.checked.CHECK_TIE_BREAK`, so the refined
agent's and the hybrid's) when the refined agent's mean margin ratio over the three sets is
at least 0.03 higher and its success loses at most 1 point (2 of the 200 episodes) on each
set. The hybrid's two rows are reported and not judged. What follows from a pass: the margin
tie-break becomes the default and ``experiments.compare`` reruns on test and hard; from a
fail, the default stays ``"score"``. Outcome (train families / edge / beyond): the margin
ratio 0.754 / 0.723 / 0.714 against 0.701 / 0.685 / 0.680 (**+0.042** on the mean), success
0.940 / 0.950 / 0.780 against 0.935 / 0.950 / 0.775 (+1, 0 and +1 episodes), at the same
latency: it **passes**, and ``tie_break="margin"`` is the default. The hybrid gains alike:
ratio 0.743 / 0.729 / 0.705 against 0.694 / 0.691 / 0.673, success 0.945 / 0.960 / 0.860
against 0.940 / 0.960 / 0.855. **Rerun after the best-first fix** (below; the file holds the
rerun): ratio 0.735 / 0.712 / 0.703 against 0.701 / 0.685 / 0.683, **+0.027**, the same
successes: the rule **fails**. Part of the first run's gain came from the unsorted return
(the checked agent then took the widest complete survivor among those at least as good as
the start's first, not only among the best). The tie-break stays in the defaults only as
part of the widened refinement, whose rule had it in both arms.

**The paired question** (``--only paired``, ``object_seed=1``, ``results/refine_margin_paired.md``,
:data:`PAIRED_ROWS`). On test the check alone's margin ratio (0.91-0.94) is above the refined
agent's (0.73-0.77), but each is a mean over the episodes that agent cages, and the refined
agent cages more, the harder shapes included. The two on the episodes that both cage say
whether the refinement narrows the check's cages. A measurement: it chooses nothing.
Outcome: on the 185, 180 and 118 episodes that the reference and both agents cage (train
families / edge / beyond), the check's ratio 0.916 / 0.905 / 0.887 and the refined agent's
0.757 / 0.736 / 0.726: the refinement narrows them. Rerun after the best-first fix (below),
with the widened refinement as a fourth row (added after the widening rule): before the
widening 0.727 / 0.727 / 0.712 on 186 / 180 / 118 episodes (the check's 0.914 / 0.905 /
0.887), with it **0.850 / 0.798 / 0.793** on 185 / 179 / 120 (the check's 0.916 / 0.906 /
0.901): the widening gives back most of what the refinement took, not all.

**Widening the survivors** (``--only widen``, ``object_seed=1``, ``results/refine_margin_widen.md``,
:data:`WIDEN_ROWS`). Since the refinement narrows the check's cages, it can instead rank its
equally robust survivors by the larger perceived margin and run every round
(``refine_rank="margin"``, ``refine_until="rounds"``): once its survivors hold on all 64
draws, the later rounds widen them. A diagnostic on the episodes that had chosen the tie-break
(the reference and the refined agent at the defaults as above): ranked by margin over the 4
rounds, margin ratio 0.816 / 0.777 / 0.765 (+0.041 on the mean) and success 0.975 / 0.960 /
0.780 (beyond -4 episodes); from 8 elites 0.836 / 0.792 / 0.760 at 3.7 times the latency;
over 6 rounds 0.852 / 0.795 / 0.795 (+0.069) and success 0.980 / 0.955 / 0.805 (+1, 0, +1
episodes) at 1.8 times the latency (108 against 61 ms on the loaded machine). The hybrid
with the 4-round option: 0.836 / 0.802 / 0.763 against 0.776 / 0.767 / 0.735, success
0.985 / 0.980 / 0.830 against 0.985 / 0.980 / 0.840. (The gains are against the first run's
baseline, before the best-first fix below. Rerun after it, the option rows are the same and
the baseline's are 0.737 / 0.732 / 0.718 at success 0.980 / 0.955 / 0.800, the hybrid's 0.750
/ 0.757 / 0.725 at 0.990 / 0.980 / 0.840; the file holds the rerun.)

**Ties under the widening** (``--only widen_ties --object-seed 7``,
``results/refine_margin_widen_ties_object_seed7.md``, :data:`WIDEN_TIE_ROWS`; a diagnostic on
the widening rule's episodes, asked after the tie-break's rule failed its rerun): the widened
refinement with ties to the score, margin ratio 0.834 / 0.775 / 0.738 at success 0.940 /
0.930 / 0.815, against 0.838 / 0.777 / 0.736 at the same successes with ties to the margin;
the hybrid 0.823 / 0.761 / 0.744 against 0.827 / 0.763 / 0.742, the same successes. Under the
widening the tie-break makes no difference, so the default keeps it.

**The widening rule, fixed before its run** (``--only widen_rule --object-seed 7``,
``results/refine_margin_widen_rule_object_seed7.md``, :data:`WIDEN_RULE_ROWS`; catalogue seed
7 was never drawn before; 200 episodes per set). The 6-round option (:data:`WIDEN`) replaces
the defaults of :class:`~agents.scorer.checked.CheckedScorerAgent` (so the refined agent's and
the hybrid's) when the refined agent's mean margin ratio over the three sets is at least 0.03
higher, its success loses at most 1 point (2 of the 200 episodes) on each set, and the
hybrid's success with the option loses at most 1 point on each set too. What follows from a
pass: the option becomes the default and ``experiments.compare`` reruns on test and hard, and
the latency benchmark; from a fail, the defaults stay. Outcome (train families / edge /
beyond): the refined agent's margin ratio 0.838 / 0.777 / 0.736 against 0.773 / 0.708 / 0.675
(**+0.065** on the mean), its success 0.940 / 0.930 / 0.815 against 0.945 / 0.920 / 0.785 (-1,
+2, +6 episodes), the hybrid's 0.960 / 0.980 / 0.895 against 0.970 / 0.985 / 0.900 (-2, -1,
-1; its ratio 0.827 / 0.763 / 0.742 against 0.758 / 0.704 / 0.712), median latency 94.6
against 62.6 ms (hybrid 112.8 against 84.3) on the loaded machine: it **passes**, and
:data:`agents.scorer.checked.REFINE_ROUNDS`, ``REFINE_UNTIL`` and ``REFINE_RANK`` are the
defaults. That run's baseline rows came before
:func:`analytic.robust_search.refine_placements` returned its survivors best first in every
case (a fix its hypothesis test asked for the same day: a refinement that stops before its
first round, as "until the best holds" can, handed back its start unsorted, and the checked
agent took the first complete one). The fix leaves the option's rows identical and changes
only the baseline's; rerun after it (the file holds the rerun, its latencies taken with CI
on the cores): the baseline's ratio 0.747 / 0.694 / 0.673 (the hybrid's 0.734 / 0.691 /
0.709), the same successes, the gain **+0.079**: it passes again. Every question of this
module was asked before the widening became the default, so its rows start from
:func:`agents.scorer.checked.before_widening_kwargs`, the refinement of their time (the
paired table's fourth row is the widening itself). The tables were rerun after the best-first fix.

**The refinement's budget** (``--only budget``, ``object_seed=1``,
``results/refine_margin_budget.md``, :data:`BUDGET_ROWS`; a diagnostic, asked once the
evaluator's warm-started fit depth had made the refined agent about three times faster,
with the 20 ms latency target in view). From the widened defaults (4 elites x 8 children x
6 rounds on 64 draws), each option halves one factor. Success (train families / edge /
beyond) and margin ratio: the defaults 0.980 / 0.955 / 0.805 at 0.852 / 0.795 / 0.795; on 32
draws 0.970 / 0.945 / 0.805 at **0.882 / 0.882 / 0.862** (+0.061 on the mean); from 2 elites
0.960 / 0.950 / 0.770 at 0.845 / 0.803 / 0.806; 4 children 0.960 / 0.955 / 0.750 at 0.810 /
0.778 / 0.795; 2 elites on 32 draws 0.970 / 0.935 / 0.750 at 0.875 / 0.868 / 0.856; the
hybrid 0.985 / 0.985 / 0.840 (0.864 / 0.813 / 0.788), with 2 elites on 32 draws 0.980 /
0.975 / 0.820. Fewer draws widen the cages: survivors hold on all 32 draws sooner, so more
of the rounds rank them by margin. Halving the elites or the children costs success on
beyond (7 to 11 episodes). The table's latencies were taken with two workers on the two
cores; ``experiments.bench_agents`` times the defaults alone.

**The draws rule, fixed before its run** (``--only draws_rule --object-seed 8``,
``results/refine_margin_draws_rule_object_seed8.md``, :data:`DRAWS_RULE_ROWS`; catalogue
seed 8 was never drawn before; 200 episodes per set). The refinement's draws
(``refine_samples``, which are also the hybrid's comparison's) fall from 64 to 32 in the
defaults of :class:`~agents.scorer.checked.CheckedScorerAgent` when, as for the widening
rule, the refined agent's mean margin ratio over the three sets is at least 0.03 higher,
its success loses at most 1 point (2 of the 200 episodes) on each set, and the hybrid's
success with the option loses at most 1 point on each set too. What follows from a pass:
the option becomes the default and ``experiments.compare`` reruns on test and hard, and the
latency benchmark; from a fail, the defaults stay. Outcome (train families / edge / beyond):
the refined agent's margin ratio 0.842 / 0.854 / 0.823 against 0.789 / 0.793 / 0.747
(**+0.063** on the mean), its success 0.960 / 0.910 / 0.830 against 0.955 / 0.920 / 0.810
(+1, -2, +4 episodes), the hybrid's 0.960 / 0.930 / 0.865 against 0.965 / 0.950 / 0.865 (-1,
**-4**, 0; its ratio 0.859 / 0.851 / 0.837 against 0.810 / 0.806 / 0.784), median latency
29.2 against 40.4 ms (hybrid 31.9 against 48.6) with two workers on the two cores: the
hybrid loses 2 points on edge, so the rule **fails** and the defaults keep 64 draws.

**The hybrid's comparison on its own draws** (``--only draws_compete --object-seed 8``,
``results/refine_margin_draws_compete_object_seed8.md``, :data:`DRAWS_COMPETE_ROWS`; a
diagnostic on the draws rule's episodes): the hybrid refining on 32 draws but comparing
the learned choice with the plan on 64 (``compete_samples=64``, the comparison of before)
cages 0.960 / 0.940 / 0.880 against the defaults' 0.965 / 0.950 / 0.865 (-1, -2, +3
episodes), margin ratio 0.859 / 0.848 / 0.824 against 0.810 / 0.806 / 0.784: the edge set's
loss under the draws rule came mostly from comparing on 32 draws.

**The draws rule on its own comparison, fixed before its run** (``--only draws_rule2
--object-seed 9``, ``results/refine_margin_draws_rule2_object_seed9.md``,
:data:`DRAWS_RULE2_ROWS`; catalogue seed 9 was never drawn before; 200 episodes per set).
The refinement's draws fall from 64 to 32 and the competing fallback keeps comparing on 64
(``refine_samples=32``, ``compete_samples=64``) in the defaults of
:class:`~agents.scorer.checked.CheckedScorerAgent` under the widening rule's conditions: the
refined agent's mean margin ratio over the three sets at least 0.03 higher, its success
losing at most 1 point (2 of the 200 episodes) on each set, and the hybrid's success with
the option losing at most 1 point on each set too. A pass makes the option the default and
reruns ``experiments.compare`` on test and hard and the latency benchmark; a fail keeps the
defaults. Outcome (train families / edge / beyond): the refined agent's margin ratio 0.901
/ 0.815 / 0.826 against 0.850 / 0.783 / 0.777 (**+0.044** on the mean), its success 0.970 /
0.965 / 0.835 against 0.980 / 0.970 / 0.800 (-2, -1, +7 episodes), the hybrid's 0.975 / 0.970
/ 0.905 against 0.985 / 0.975 / 0.860 (-2, -1, +9; its ratio 0.880 / 0.801 / 0.787 against
0.831 / 0.768 / 0.747), median latency 28.0 against 36.2 ms (hybrid 31.3 against 45.4) with
two workers on the two cores: it **passes**, and
:data:`agents.scorer.checked.REFINE_SAMPLES` (32) and ``COMPETE_SAMPLES`` (64) are the
defaults. The rows of this module pin the draws of their time (:data:`WIDEN` and
:func:`agents.scorer.checked.before_widening_kwargs` hold 64).

**The hybrid's comparison** (``--only compete --object-seed 8``,
``results/refine_margin_compete_object_seed8.md``, :data:`COMPETE_ROWS`; a diagnostic on
the draws rule's episodes, at the defaults since the second draws rule). On test the
competing hybrid is under the depth oracle and, in ``experiments.fallback_tradeoff``, under
the plain hand-over at every threshold from 0.5 up (tied at 0.25), so the comparison looked
like the weak part. Here
(train families / edge / beyond) the hybrid cages 0.960 / 0.940 / 0.880; compared at 3 mm
0.965 / 0.940 / 0.865, at 4 mm 0.960 / 0.935 / 0.860; keeping the learned choice only when
it leads by 0.05 0.960 / 0.940 / 0.870, by 0.1 0.965 / 0.940 / 0.870; the plain hand-over
0.960 / 0.940 / 0.840; the depth oracle 0.960 / 0.950 / 0.835. On these episodes the
competing hybrid is at or above the oracle on the sum of the sets, competing beats handing
over by 8 episodes on ``beyond``, and no variant of the comparison gains: nothing here for
a rule, and the defaults stay. What the test set shows and validation does not is the
test families' own shapes (the validation sets' are the train families, their ``edge`` and
``beyond`` ranges).

**The search's budget** (``--only search --object-seed 9``,
``results/refine_margin_search_object_seed9.md``, :data:`SEARCH_ROWS`; a diagnostic on the
second draws rule's episodes, asked with the 20 ms latency target in view, since the
scorer's CEM search is the largest stage of a refined decision). The defaults' rows repeat
the draws rule's option rows exactly (the refined agent 0.970 / 0.965 / 0.835 at 0.901 /
0.815 / 0.826; the hybrid 0.975 / 0.970 / 0.905). A smaller search costs success on
``beyond``: CEM 3 x 256 0.980 / 0.970 / **0.790** (-9 episodes there), 4 x 128 0.965 / 0.950
/ **0.780** (-11), 3 x 128 0.965 / 0.960 / **0.770** (-13); one refinement round fewer 0.980
/ 0.960 / 0.810 (-5); both 0.960 / 0.950 / 0.760 (-15); the hybrid with 3 x 128 0.975 /
0.960 / 0.885 (-4 on beyond), with one round fewer as well 0.985 / 0.960 / 0.885. The margin
ratios stay at 0.77-0.86. The latency falls by 8-10% for the smaller searches (15.4 to
14.0, 14.1 and 13.9 ms), 10% for one round fewer (13.8) and 22% for both (12.0), with two
workers on the two cores. The search's budget buys success
on the range beyond the training objects, so the latency has to come from exact savings,
and no rule is asked.

**The fresh comparison, fixed before its run** (``--only compete_fresh --object-seed 10``,
``results/refine_margin_compete_fresh_object_seed10.md``, :data:`COMPETE_FRESH_ROWS`;
catalogue seed 10 was never drawn before; 200 episodes per set). The hybrid compares its
learned choice with the planner's plan on 64 draws of the refinement's stream, and the
first 32 of them are the very draws the learned choice was refined on and chosen for
holding on. The question was whether a comparison on 64 draws of another stream does
better. It replaces the shared draws in the defaults of
:class:`~agents.scorer.checked.CheckedScorerAgent`
(:data:`agents.scorer.checked.COMPETE_DRAWS_DEFAULT`) when the hybrid's success summed
over the three sets is at least 3 episodes higher (of 600: half a point) and it loses at
most 1 point (2 of the 200 episodes) on each set (:func:`fresh_rule_passes`). Only the
hybrid's comparison changes: the refined agent and the check decide as before, and the
latency is the same (as many draws). A pass makes the option the default and reruns
``experiments.compare`` on test and hard (paired with the run before) and
``experiments.fallback_tradeoff``; a fail keeps ``"shared"``. Outcome (train families /
edge / beyond): the hybrid cages 0.970 / 0.970 / 0.900 with either draws (+0, +0, +0
episodes; one episode whose outcome changed each way on the train families and on
``beyond``, none on ``edge``), its margin ratio 0.888 / 0.851 / 0.807 against 0.885 / 0.851
/ 0.808; the depth oracle 0.970 / 0.975 / 0.820. The rule **fails** (+0 in sum, +3 asked),
and the default stays ``"shared"``. **Its premise was half wrong**, as a review found after
the run: the planner draws its errors from ``default_rng([seed, k])`` too (seed 0, k = 1-5),
so at the depth oracle's 2 mm the shared comparison draws are the planner's own 64 search
draws, on all of which the plan was refined (the learned choice on 32 of them: both scores
optimistic, the plan's more), and the run's other stream, ``default_rng([0, 4])`` (then
called "fresh"; the row is now ``compete_draws=(0, 4)``), is the planner's final-choice
stream, whose first 64 draws the plan was chosen on among its final candidates. The run
compared two streams that both favour the plan.

**The comparison on a stream of its own, fixed before its run** (``--only compete_own
--object-seed 11``, ``results/refine_margin_compete_own_object_seed11.md``,
:data:`COMPETE_OWN_ROWS`; catalogue seed 11 was never drawn before; 200 episodes per set).
The question the first rule meant to ask: the comparison on
:data:`agents.scorer.checked.COMPETE_FRESH_STREAM`, which neither the learned choice nor the
plan was chosen on (``compete_draws="fresh"``), against the shared draws, which favour the
plan. The same rule as above (:func:`fresh_rule_passes`: at least 3 episodes of 600 gained
in sum, at most 1 point lost on any set) and the same consequences. Outcome (train families
/ edge / beyond): the hybrid cages 0.960 / 0.965 / 0.865 on its own stream against 0.965 /
0.965 / 0.870 on the shared draws (-1, +0, -1 episodes; caged only on its own stream / only
on the shared: 0 / 1, 0 / 0, 1 / 2), its margin ratio 0.868 / 0.837 / 0.819 against 0.871 /
0.832 / 0.826; the depth oracle 0.970 / 0.975 / 0.860. The rule **fails** (-2 in sum), and
the default stays ``"shared"``. The unbiased comparison, which leans less toward the plan
than the shared draws do, loses 2 episodes; with the first run's stream (also the plan's
side) it changed nothing. The shared draws' lean toward the plan is, if anything, in the
hybrid's favour, and the comparison's draws are not what separates it from the depth oracle.

**The depth oracle's sigma, fixed before its run** (``--only oracle_sigma --object-seed
12``, ``results/refine_margin_oracle_sigma_object_seed12.md``, :data:`ORACLE_SIGMA_ROWS`;
catalogue seed 12 was never drawn before; 200 episodes per set). The depth oracle plans for
2 mm of finger error per axis (:data:`agents.oracle.DEPTH_SIGMA_M`), the perceived outline's
standard deviation when it was chosen, on the crack outline; the sub-pixel outline that every
perceiving agent reads since has 1.6 mm, and the sigma was never retuned for it. The
question: the depth oracle at 1.6 mm against 2 mm, and the competing hybrid with its planner
at 1.6 mm (``planner_sigma_m``; its check, refinement and comparison stay at 2 mm). The rule
(:func:`oracle_sigma_passes`): the depth oracle at 1.6 mm cages at least 3 more episodes of
the 600 in sum and loses at most 1 point (2 episodes) on any set, and the hybrid with its
planner at 1.6 mm loses at most 1 point on any set. What follows from a pass:
:data:`agents.oracle.DEPTH_SIGMA_M` becomes 1.6 mm (the depth oracle's and the hybrid's
planner) and ``experiments.compare`` reruns on test and hard; from a fail, it stays 2 mm.
Outcome (train families / edge / beyond): the depth oracle cages 0.980 / 0.975 / 0.795 at
1.6 mm against 0.975 / 0.980 / 0.825 at 2 mm (+1, -1, -6 episodes), the hybrid 0.980 / 0.965
/ 0.825 with its planner at 1.6 mm against 0.985 / 0.975 / 0.845 (-1, -2, -4). The rule
**fails** on both counts (-6 in sum, +3 asked; 6 and 4 lost on ``beyond``, 2 allowed), and
the sigma stays 2 mm. The smaller sigma plans wider cages of the perceived outline (the
oracle's margin ratio 0.809 / 0.775 / 0.803 against 0.733 / 0.692 / 0.787) that hold less
often on the narrower shapes of ``beyond``: the 2 mm is worth more than the outline's own
error, as a margin for what the outline misses there. On these episodes, as on seeds 5 and
8, the hybrid at the defaults is above the depth oracle in sum (+5 episodes of 600).

**The depth oracle's sigma the other way, fixed before its run** (``--only oracle_sigma_up
--object-seed 13``, ``results/refine_margin_oracle_sigma_up_object_seed13.md``,
:data:`ORACLE_SIGMA_UP_ROWS`; catalogue seed 13 was never drawn before; 200 episodes per
set). The 1.6 mm run lost its episodes on ``beyond``, where the smaller sigma's wider
perceived cages held less often: a larger sigma than the outline's error may hold more
there. The same question at 2.4 mm (2 mm plus the 0.4 mm that the first run took away), by
the same rule (:func:`oracle_sigma_passes`, at 2.4 mm) and with the same consequences: a
pass makes :data:`agents.oracle.DEPTH_SIGMA_M` 2.4 mm and reruns ``experiments.compare``;
a fail keeps 2 mm. Outcome (train families / edge / beyond): the depth oracle cages 0.970 /
0.975 / 0.785 at 2.4 mm against 0.970 / 0.970 / 0.815 at 2 mm (+0, +1, -6 episodes), the
hybrid 0.965 / 0.970 / 0.825 with its planner at 2.4 mm against 0.965 / 0.965 / 0.830 (+0,
+1, -1). The rule **fails** (-5 in sum, +3 asked; 6 lost on ``beyond``, 2 allowed), and the
sigma stays 2 mm. The larger sigma plans narrower cages (margin ratio 0.729 / 0.677 / 0.690
against 0.770 / 0.723 / 0.714) and loses on ``beyond`` as the smaller one did: 2 mm is
better than either neighbour there, on two fresh draws. On these episodes the hybrid at the
defaults is 1 episode above the depth oracle in sum (-1, -1, +3).

``python -m experiments.refine_margin`` (``--only
diagnostic|rule|paired|widen|widen_rule|widen_ties|budget|draws_rule|draws_compete|draws_rule2|compete|search|compete_fresh|compete_own|oracle_sigma|oracle_sigma_up``,
default diagnostic; several, comma-separated, run in one pool of workers and write one file
each, the same files as their runs one at a time; ``--object-seed``, default 1, another
suffixing the file's name;
``--episodes``, default 200 per set; ``--workers``, default 2; ``--smoke``: an untrained
scorer without an actor, 2 episodes per set, output in ``runs/smoke/``)
"""

from __future__ import annotations

import argparse
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from analytic.checks import positive_int
from analytic.files import out_folder

from . import ROOT, write_lines

__all__ = [
    "BUDGET_ROWS",
    "COMPETE_FRESH_ROWS",
    "COMPETE_OWN_ROWS",
    "COMPETE_ROWS",
    "NOW",
    "ORACLE_SIGMA_ROWS",
    "ORACLE_SIGMA_UP_ROWS",
    "DRAWS_COMPETE_ROWS",
    "DRAWS_RULE2_ROWS",
    "DRAWS_RULE_ROWS",
    "PAIRED_ROWS",
    "ROWS",
    "RULE_ROWS",
    "WIDEN",
    "WIDEN_ROWS",
    "WIDEN_RULE_ROWS",
    "WIDEN_TIE_ROWS",
    "SEARCH_ROWS",
    "fresh_rule_passes",
    "main",
    "oracle_sigma_passes",
]

#: Every question of this module was asked before the widening rule, so every agent row
#: starts from the refinement of that time
#: (:func:`agents.scorer.checked.before_widening_kwargs`, merged under the row's keywords in
#: :func:`_agent`); "the defaults" in a row's label are those of then. :data:`WIDEN` is the
#: widening option (the defaults since its rule): 6 rounds, every one run, equally robust
#: survivors ranked by the larger perceived margin, on the 64 draws of its time (the draws
#: rules below asked for 32).
WIDEN = dict(refine_rank="margin", refine_until="rounds", refine_rounds=6, refine_samples=64)
#: The defaults since the second draws rule: the widening on 32 draws (the comparison's 64
#: are the class default).
NOW = dict(WIDEN, refine_samples=32)


#: The rows: (label, the refined agent's keywords); None: an oracle row named by its label.
ROWS = (
    ("privileged robust oracle (the reference)", None),
    ("depth oracle", None),
    (
        "refined at the defaults before (2 mm draws, until the best holds)",
        dict(tie_break="score"),
    ),
    ("refined until every survivor holds", dict(refine_until="all", tie_break="score")),
    ("refined on 3 mm draws", dict(refine_sigma_m=0.003, tie_break="score")),
    (
        "refined on 3 mm draws, until every survivor holds",
        dict(refine_sigma_m=0.003, refine_until="all", tie_break="score"),
    ),
    ("refined, ties to the larger perceived margin", dict(tie_break="margin")),
    # after the rule: more equally robust survivors for the margin to choose among
    (
        "refined until every survivor holds, ties to the margin",
        dict(refine_until="all", tie_break="margin"),
    ),
    (
        "refined from 8 elites until every survivor holds, ties to the margin",
        dict(refine_elites=8, refine_until="all", tie_break="margin"),
    ),
)

#: The rule's rows, in the same form; ``hybrid=True`` makes the row the hybrid of compare
#: (:func:`~agents.scorer.checked.hybrid_kwargs`), ``check_alone=True`` its check alone.
RULE_ROWS = (
    ROWS[0],
    ("refined, ties to the score", dict(tie_break="score")),
    ("refined, ties to the larger perceived margin", dict(tie_break="margin")),
    ("competing hybrid at 0.8, ties to the score", dict(tie_break="score", hybrid=True)),
    (
        "competing hybrid at 0.8, ties to the larger perceived margin",
        dict(tie_break="margin", hybrid=True),
    ),
)


#: The paired question's rows: does the refinement narrow the check's cages, or do the shapes
#: the check fails on admit only narrow ones? The check alone as ``experiments.compare`` runs
#: it (32 candidates at 1 mm, no refinement) and the refined agent at the defaults.
PAIRED_ROWS = (
    ROWS[0],
    ("the check alone (as in compare)", dict(check_alone=True)),
    ("refined at the defaults before the widening", {}),
    # added after the widening rule: the refinement that it made the default
    ("refined with the widening (the defaults since its rule)", WIDEN),
)


#: The widening diagnostic's rows: the refinement ranking equally robust survivors by the
#: larger perceived margin and running every round (``refine_rank="margin"``,
#: ``refine_until="rounds"``), so that once its survivors hold it widens them.
WIDEN_ROWS = (
    ROWS[0],
    ("refined at the defaults", {}),
    (
        "refined, survivors ranked by margin, every round",
        dict(refine_rank="margin", refine_until="rounds"),
    ),
    (
        "refined from 8 elites, survivors ranked by margin, every round",
        dict(refine_rank="margin", refine_until="rounds", refine_elites=8),
    ),
    (
        "refined, survivors ranked by margin, 6 rounds",
        dict(refine_rank="margin", refine_until="rounds", refine_rounds=6),
    ),
    ("competing hybrid at 0.8 (the defaults)", dict(hybrid=True)),
    (
        "competing hybrid at 0.8, survivors ranked by margin, every round",
        dict(refine_rank="margin", refine_until="rounds", hybrid=True),
    ),
)


#: The widening rule's rows (``--only widen_rule``): the option that the widening diagnostic
#: favoured (6 rounds, survivors ranked by margin, every round) against the defaults, for the
#: refined agent (rows 1, 2) and the hybrid (rows 3, 4).
WIDEN_RULE_ROWS = (
    ROWS[0],
    ("refined at the defaults", {}),
    ("refined, survivors ranked by margin, 6 rounds", WIDEN),
    ("competing hybrid at 0.8 (the defaults)", dict(hybrid=True)),
    ("competing hybrid at 0.8, survivors ranked by margin, 6 rounds", dict(WIDEN, hybrid=True)),
)


#: After the best-first fix the tie-break's own rule fails on its rerun (+0.027, 0.03 asked),
#: so its share in the widened default is asked here (``--only widen_ties``, a diagnostic on
#: the widening rule's episodes, ``--object-seed 7``): the widening with ties to the score.
WIDEN_TIE_ROWS = (
    ROWS[0],
    ("refined with the widening, ties to the score", dict(WIDEN, tie_break="score")),
    (
        "competing hybrid at 0.8 with the widening, ties to the score",
        dict(WIDEN, tie_break="score", hybrid=True),
    ),
)


#: The budget diagnostic's rows (``--only budget``): the widened refinement (the defaults)
#: on fewer evaluations, to see what the latency target (20 ms a decision) would cost. Its
#: evaluations are ``elites x (1 + rounds x children) x draws``: 4 x 49 x 64 = 12,544 at the
#: defaults; each option halves one factor.
BUDGET_ROWS = (
    ROWS[0],
    ("refined at the defaults (4 elites, 8 children, 64 draws)", WIDEN),
    ("refined on 32 draws", dict(WIDEN, refine_samples=32)),
    ("refined from 2 elites", dict(WIDEN, refine_elites=2)),
    ("refined with 4 children a survivor", dict(WIDEN, refine_children=4)),
    ("refined from 2 elites on 32 draws", dict(WIDEN, refine_elites=2, refine_samples=32)),
    (
        "refined from 2 elites, 4 children, 32 draws",
        dict(WIDEN, refine_elites=2, refine_children=4, refine_samples=32),
    ),
    ("competing hybrid at 0.8 (the defaults)", dict(WIDEN, hybrid=True)),
    (
        "competing hybrid at 0.8, refined from 2 elites on 32 draws",
        dict(WIDEN, refine_elites=2, refine_samples=32, hybrid=True),
    ),
)


#: The draws rule's rows (``--only draws_rule``): the refinement on 32 draws against the
#: defaults' 64, for the refined agent (rows 1, 2) and the hybrid (rows 3, 4).
DRAWS_RULE_ROWS = (
    ROWS[0],
    ("refined at the defaults (64 draws)", WIDEN),
    ("refined on 32 draws", dict(WIDEN, refine_samples=32)),
    ("competing hybrid at 0.8 (the defaults)", dict(WIDEN, hybrid=True)),
    (
        "competing hybrid at 0.8, refined on 32 draws",
        dict(WIDEN, refine_samples=32, compete_samples=32, hybrid=True),
    ),
)


#: After the draws rule failed on the hybrid (-4 episodes on edge), a diagnostic on its
#: episodes (``--only draws_compete --object-seed 8``): the hybrid refining on 32 draws but
#: comparing the learned choice with the plan on 64, as before the option.
DRAWS_COMPETE_ROWS = (
    ROWS[0],
    ("competing hybrid at 0.8 (the defaults)", dict(WIDEN, hybrid=True)),
    (
        "competing hybrid at 0.8, refined on 32 draws, competing on 64",
        dict(WIDEN, refine_samples=32, compete_samples=64, hybrid=True),
    ),
)


#: The second draws rule's rows (``--only draws_rule2``): the refinement on 32 draws, the
#: hybrid's comparison on 64, against the defaults, for the refined agent (rows 1, 2) and the
#: hybrid (rows 3, 4).
DRAWS_RULE2_ROWS = DRAWS_RULE_ROWS[:4] + DRAWS_COMPETE_ROWS[2:]


#: The hybrid's comparison (``--only compete``, a diagnostic on the first draws rule's
#: episodes, ``--object-seed 8``): the competing fallback keeps the learned choice only when
#: it scores higher than the plan on the perceived outline, and on test competing costs
#: points against the plain hand-over at every threshold from 0.5 up
#: (``results/fallback_tradeoff.md``).
#: Wider comparison draws (3 and 4 mm, for the outline's error as well as the fingers'),
#: a lead the learned choice must beat the plan by, and the plain hand-over for reference.
COMPETE_ROWS = (
    ROWS[0],
    ("competing hybrid at 0.8 (the defaults)", dict(NOW, hybrid=True)),
    ("competing hybrid, compared at 3 mm", dict(NOW, hybrid=True, compete_sigma_m=0.003)),
    ("competing hybrid, compared at 4 mm", dict(NOW, hybrid=True, compete_sigma_m=0.004)),
    ("competing hybrid, the learned choice by 0.05", dict(NOW, hybrid=True, compete_lead=0.05)),
    ("competing hybrid, the learned choice by 0.1", dict(NOW, hybrid=True, compete_lead=0.1)),
    ("the plain hand-over at 0.8", dict(NOW, hybrid=True, fallback_competes=False)),
    ("depth oracle", None),
)


#: The search's budget (``--only search``, a diagnostic on the second draws rule's episodes,
#: ``--object-seed 9``, asked with the 20 ms latency target in view): the scorer's CEM
#: search is the largest stage of a refined decision (``experiments.bench_agents``' stage
#: table), the refinement the next. Smaller searches (iterations x population; the defaults
#: 4 x 256) and one round fewer, for the refined agent and the hybrid, at the defaults
#: otherwise (:data:`NOW`).
SEARCH_ROWS = (
    ROWS[0],
    ("refined at the defaults (CEM 4 x 256, 6 rounds)", NOW),
    ("refined, CEM 3 x 256", dict(NOW, iterations=3)),
    ("refined, CEM 4 x 128", dict(NOW, population=128)),
    ("refined, CEM 3 x 128", dict(NOW, iterations=3, population=128)),
    ("refined, 5 rounds", dict(NOW, refine_rounds=5)),
    ("refined, CEM 3 x 128, 5 rounds", dict(NOW, iterations=3, population=128, refine_rounds=5)),
    ("competing hybrid at 0.8 (the defaults)", dict(NOW, hybrid=True)),
    ("competing hybrid, CEM 3 x 128", dict(NOW, iterations=3, population=128, hybrid=True)),
    (
        "competing hybrid, CEM 3 x 128, 5 rounds",
        dict(NOW, iterations=3, population=128, refine_rounds=5, hybrid=True),
    ),
)


#: The fresh comparison's rule (``--only compete_fresh --object-seed 10``): the competing
#: hybrid at the defaults (its comparison on the refinement's stream) against the same hybrid
#: comparing on draws of their own, and the depth oracle for reference.
COMPETE_FRESH_ROWS = (
    ROWS[0],
    ("competing hybrid at 0.8 (the defaults: the refinement's draws)", dict(NOW, hybrid=True)),
    (
        "competing hybrid at 0.8, compared on the stream [0, 4] (the planner's final choice's)",
        dict(NOW, hybrid=True, compete_draws=(0, 4)),
    ),
    ("depth oracle", None),
)

#: The comparison on a stream of its own (``--only compete_own --object-seed 11``): the
#: defaults against ``compete_draws="fresh"``, which no part of the agent or the planner
#: draws from, and the depth oracle for reference.
COMPETE_OWN_ROWS = (
    COMPETE_FRESH_ROWS[0],
    COMPETE_FRESH_ROWS[1],
    (
        "competing hybrid at 0.8, compared on a stream of its own",
        dict(NOW, hybrid=True, compete_draws="fresh"),
    ),
    ("depth oracle", None),
)


#: The depth oracle's sigma (``--only oracle_sigma --object-seed 12``): the depth oracle at
#: 2 mm (the default) and at 1.6 mm, and the competing hybrid with its planner at each (its
#: check, refinement and comparison at their 2 mm). ``oracle=True``: an
#: :class:`~agents.oracle.OracleAgent` with the row's planner keywords.
ORACLE_SIGMA_ROWS = (
    ROWS[0],
    ("depth oracle at 2 mm (the default)", dict(oracle=True)),
    ("depth oracle at 1.6 mm", dict(oracle=True, sigma_m=0.0016)),
    ("competing hybrid at 0.8 (the defaults: its planner at 2 mm)", dict(NOW, hybrid=True)),
    (
        "competing hybrid at 0.8, its planner at 1.6 mm",
        dict(NOW, hybrid=True, planner_sigma_m=0.0016),
    ),
)


#: The depth oracle's sigma the other way (``--only oracle_sigma_up --object-seed 13``): as
#: :data:`ORACLE_SIGMA_ROWS`, at 2.4 mm.
ORACLE_SIGMA_UP_ROWS = (
    ROWS[0],
    ORACLE_SIGMA_ROWS[1],
    ("depth oracle at 2.4 mm", dict(oracle=True, sigma_m=0.0024)),
    ORACLE_SIGMA_ROWS[3],
    (
        "competing hybrid at 0.8, its planner at 2.4 mm",
        dict(NOW, hybrid=True, planner_sigma_m=0.0024),
    ),
)


def oracle_sigma_passes(oracle_change: list[int], hybrid_change: list[int], episodes: int) -> bool:
    """The depth oracle's sigma rule (the module's docstring): the oracle's success change
    per set (``oracle_change``, episodes) passes :func:`fresh_rule_passes` (at least 3 in
    sum, at most 1 point of ``episodes`` lost on any set), and the hybrid's
    (``hybrid_change``) loses at most 1 point on any set.

    >>> oracle_sigma_passes([2, 1, 0], [-2, 0, 5], 200)
    True
    >>> oracle_sigma_passes([2, 1, 0], [-3, 0, 5], 200)
    False
    >>> oracle_sigma_passes([1, 1, 0], [0, 0, 0], 200)
    False
    """
    return fresh_rule_passes(oracle_change, episodes) and all(
        d >= -0.01 * episodes for d in hybrid_change
    )


def fresh_rule_passes(success_change: list[int], episodes: int) -> bool:
    """The fresh comparison's rule (the module's docstring): the hybrid's success change
    (``success_change``, episodes per set) at least 3 episodes in sum, and no less than minus 1
    point of ``episodes`` on any set.

    >>> fresh_rule_passes([1, 1, 1], 200), fresh_rule_passes([5, -2, 0], 200)
    (True, True)
    >>> fresh_rule_passes([1, 1, 0], 200), fresh_rule_passes([8, -3, 0], 200)
    (False, False)
    """
    ok = all(d >= -0.01 * episodes for d in success_change)
    return sum(success_change) >= 3 and ok


def _paired_lines(recs: dict, sets, rows: tuple = PAIRED_ROWS) -> list[str]:
    """The margin ratios of the check alone (row 1 of ``rows``) and of each refined agent
    (rows 2 on) on the episodes that the reference, the check and that refined agent all
    cage, per set and refined agent."""
    lines = [
        "",
        "On the episodes that the reference, the check alone and the refined agent all cage "
        "(the same episodes for the two):",
        "",
        "| refined agent | set | episodes | margin ratio, the check alone | margin ratio, "
        "refined |",
        "|---|---|---|---|---|",
    ]
    for j in range(2, len(rows)):
        for st in sets:
            ref, chk, fin = recs[(0, st)], recs[(1, st)], recs[(j, st)]
            both = [
                k
                for k in range(len(ref))
                if ref[k].success and chk[k].success and fin[k].success and ref[k].margin_m > 0
            ]
            head = f"| {rows[j][0]} | {st} | {len(both)} | "
            if not both:
                lines.append(head + "n/a | n/a |")
                continue
            ratio = [np.mean([r[k].margin_m / ref[k].margin_m for k in both]) for r in (chk, fin)]
            lines.append(head + f"{ratio[0]:.3f} | {ratio[1]:.3f} |")
    return lines


def _agent(rows: tuple, i: int, smoke: bool):
    """The agent of row ``i`` of ``rows`` (built in the worker)."""
    import torch

    from agents.oracle import OracleAgent, PrivilegedOracleAgent
    from agents.scorer.checked import (
        CheckedScorerAgent,
        before_widening_kwargs,
        check_alone_kwargs,
        hybrid_kwargs,
    )
    from agents.scorer.model import ScorerNet

    label, kw = rows[i]
    if kw is None:
        return PrivilegedOracleAgent() if i == 0 else OracleAgent()
    if kw.get("oracle"):  # the depth oracle with the row's planner keywords
        return OracleAgent(**{k: v for k, v in kw.items() if k != "oracle"})
    kw = {**before_widening_kwargs(), **kw}
    if kw.pop("hybrid", False):  # the hybrid's keywords, under the row's own
        kw = {**hybrid_kwargs(), **kw}
    if kw.pop("check_alone", False):
        kw.update(check_alone_kwargs())
    models = ROOT / "models"
    if smoke:  # the same untrained net in every worker, whichever jobs it ran before
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(0)
            net = ScorerNet(width=4, embed=8)
        actor, search = None, dict(iterations=2, population=32)
    else:
        net, actor, search = models / "scorer" / "seed0.pt", models / "actor" / "seed0.pt", {}
    return CheckedScorerAgent(net, rng=np.random.default_rng(0), actor=actor, **{**search, **kw})


def _records(job) -> list:
    """The :class:`agents.evaluation.EpisodeRecord` of row ``i`` on every episode of set
    ``st`` (a worker's job)."""
    rows, i, st, episodes, object_seed, smoke = job
    import torch

    from agents.scorer.train import kept_validation

    torch.set_num_threads(1)
    # the worker's envs of set st, built by its first job of the set (seconds; a smoke job's
    # two episodes take a tenth of one)
    return kept_validation(episodes, st, object_seed).records(_agent(rows, i, smoke))


def _cells(recs: list, ref: list) -> tuple[str, str, str]:
    """Success, margin ratio and mean margin of the successes (mm) of ``recs`` against the
    reference's records ``ref`` of the same episodes."""
    from agents.evaluation import summarise

    s = summarise("row", recs, ref)
    ratio = "n/a" if np.isnan(s.margin_ratio) else f"{s.margin_ratio:.3f}"
    margin = "n/a" if np.isnan(s.mean_margin_m) else f"{1e3 * s.mean_margin_m:.2f}"
    return f"{s.success_rate:.3f}", ratio, margin


def rule_passes(ratio_gain: float, success_change: list[int], episodes: int) -> bool:
    """The rule of the module's docstring: the refined agent's mean margin ratio over the sets
    at least 0.03 higher (``ratio_gain``) and, per set, a success change (``success_change``,
    episodes) of no less than minus 1 point of ``episodes``.

    >>> rule_passes(0.03, [0, -2, 5], 200), rule_passes(0.029, [0, 0, 0], 200)
    (True, False)
    >>> rule_passes(0.05, [-3, 4, 4], 200)
    False
    """
    return ratio_gain >= 0.03 - 1e-12 and all(d >= -0.01 * episodes for d in success_change)


def _verdict(recs: dict, sets, hybrid: bool = False) -> str:
    """The rule's sentence for the refined rows 1 (the default) and 2 (the option) of
    :data:`RULE_ROWS` or :data:`WIDEN_RULE_ROWS`; with ``hybrid`` (the widening rule), also
    the hybrid rows 3 and 4, whose success may lose at most 1 point per set as well."""
    from agents.evaluation import summarise

    def change(i: int, j: int) -> list[int]:  # success of row j minus row i, per set
        return [
            sum(r.success for r in recs[(j, st)]) - sum(r.success for r in recs[(i, st)])
            for st in sets
        ]

    gain = []
    for st in sets:
        base, new = (summarise("row", recs[(i, st)], recs[(0, st)]) for i in (1, 2))
        gain.append(new.margin_ratio - base.margin_ratio)
    mean_gain, refined = float(np.mean(gain)), change(1, 2)
    episodes = len(recs[(1, sets[0])])
    ok = rule_passes(mean_gain, refined, episodes)
    text = (
        f"The rule: mean margin ratio gain {mean_gain:+.3f} (0.03 asked), the refined agent's "
        f"success change per set {', '.join(f'{d:+d}' for d in refined)} episodes"
    )
    if hybrid:
        hyb = change(3, 4)
        ok = ok and rule_passes(1.0, hyb, episodes)
        text += f", the hybrid's {', '.join(f'{d:+d}' for d in hyb)}"
    return text + " (at most 1 point lost asked): " + ("**passes**." if ok else "**fails**.")


def _fresh_verdict(recs: dict, sets) -> str:
    """The comparison rules' sentence for rows 1 (the defaults) and 2 (the other stream) of
    :data:`COMPETE_FRESH_ROWS` or :data:`COMPETE_OWN_ROWS`, with the episodes where only one
    of the two cages."""
    change, only = [], []
    for st in sets:
        a, b = recs[(1, st)], recs[(2, st)]
        change.append(sum(r.success for r in b) - sum(r.success for r in a))
        only.append(
            (
                sum(y.success and not x.success for x, y in zip(a, b, strict=True)),
                sum(x.success and not y.success for x, y in zip(a, b, strict=True)),
            )
        )
    episodes = len(recs[(1, sets[0])])
    ok = fresh_rule_passes(change, episodes)
    pairs = ", ".join(f"{n} / {m}" for n, m in only)
    lost = int(np.floor(0.01 * episodes))
    return (
        f"The rule: the hybrid's success change per set {', '.join(f'{d:+d}' for d in change)} "
        f"episodes (sum {sum(change):+d}; at least +3 in sum and at most {lost} lost per set "
        f"asked; episodes caged only with the other stream / only with the defaults': {pairs}): "
        + ("**passes**." if ok else "**fails**.")
    )


def _oracle_sigma_verdict(recs: dict, sets, rows: tuple = ORACLE_SIGMA_ROWS) -> str:
    """The depth oracle's sigma rule's sentence for the oracle rows 1 (2 mm) and 2 (the other
    sigma) and the hybrid rows 3 and 4 of ``rows`` (:data:`ORACLE_SIGMA_ROWS` or
    :data:`ORACLE_SIGMA_UP_ROWS`)."""
    other = f"{rows[2][1]['sigma_m'] * 1e3:g} mm"

    def change(i: int, j: int) -> list[int]:
        return [
            sum(r.success for r in recs[(j, st)]) - sum(r.success for r in recs[(i, st)])
            for st in sets
        ]

    oracle, hybrid = change(1, 2), change(3, 4)
    episodes = len(recs[(1, sets[0])])
    lost = int(np.floor(0.01 * episodes))
    ok = oracle_sigma_passes(oracle, hybrid, episodes)
    return (
        f"The rule: the depth oracle's success change per set at {other} "
        f"{', '.join(f'{d:+d}' for d in oracle)} episodes (sum {sum(oracle):+d}; at least +3 "
        f"in sum and at most {lost} lost per set asked), the hybrid's with its planner at "
        f"{other} {', '.join(f'{d:+d}' for d in hybrid)} (at most {lost} lost per set asked): "
        + ("**passes**." if ok else "**fails**.")
    )


#: The row tuple of each question (``--only``); the diagnostic's is :data:`ROWS`.
QUESTIONS = {
    "diagnostic": ROWS,
    "rule": RULE_ROWS,
    "paired": PAIRED_ROWS,
    "widen": WIDEN_ROWS,
    "widen_rule": WIDEN_RULE_ROWS,
    "widen_ties": WIDEN_TIE_ROWS,
    "budget": BUDGET_ROWS,
    "draws_rule": DRAWS_RULE_ROWS,
    "draws_compete": DRAWS_COMPETE_ROWS,
    "draws_rule2": DRAWS_RULE2_ROWS,
    "compete": COMPETE_ROWS,
    "search": SEARCH_ROWS,
    "compete_fresh": COMPETE_FRESH_ROWS,
    "compete_own": COMPETE_OWN_ROWS,
    "oracle_sigma": ORACLE_SIGMA_ROWS,
    "oracle_sigma_up": ORACLE_SIGMA_UP_ROWS,
}

#: The questions that are rules fixed before their runs (their files say so).
#: The rules judged by the refinement's and the hybrid's success (:func:`_verdict`).
REFINEMENT_RULES = ("rule", "widen_rule", "draws_rule", "draws_rule2")
#: The rules judged by the hybrid on another stream of draws (:func:`_fresh_verdict`).
STREAM_RULES = ("compete_fresh", "compete_own")
#: The rules judged by the depth oracle's sigma (:func:`_oracle_sigma_verdict`).
SIGMA_RULES = ("oracle_sigma", "oracle_sigma_up")
#: The questions that are rules fixed before their runs (their files say so).
RULES = REFINEMENT_RULES + STREAM_RULES + SIGMA_RULES


def questions(ap, text: str) -> list[str]:
    """The questions named in the comma-separated ``text`` (``--only``), or ``ap.error``
    (argparse's exit with a message) unless they are distinct keys of :data:`QUESTIONS` that
    write distinct files (``diagnostic`` and ``rule`` both write ``refine_margin.md``).

    >>> import argparse
    >>> questions(argparse.ArgumentParser(), "paired,compete")
    ['paired', 'compete']
    >>> questions(argparse.ArgumentParser(prog="refine_margin"), "diagnostic,rule")
    Traceback (most recent call last):
    ...
    SystemExit: 2
    """
    names = [t.strip() for t in text.split(",")]
    unknown = [n for n in names if n not in QUESTIONS]
    if unknown or len(set(names)) != len(names):
        ap.error(
            f"--only {text!r}: expected distinct names from {', '.join(QUESTIONS)}, comma-separated"
        )
    if {"diagnostic", "rule"} <= set(names):  # one file name: the second would replace it
        ap.error("--only: diagnostic and rule write the same file; run them one at a time")
    return names


def main(argv: list[str] | None = None) -> list[Path]:
    """Run the questions of ``--only`` (one or several, comma-separated: their episodes share
    one pool of workers) and write one file for each; their paths."""
    from agents.scorer.train import Validation

    ap = argparse.ArgumentParser(description="the refined agent's margins, on validation")
    ap.add_argument(
        "--only",
        default="diagnostic",
        help=f"one or more of {', '.join(QUESTIONS)}, comma-separated (default: diagnostic)",
    )
    ap.add_argument("--object-seed", type=positive_int, default=1)
    ap.add_argument("--episodes", type=positive_int, default=200)
    ap.add_argument("--workers", type=positive_int, default=2)
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--out", type=out_folder, default=None)
    a = ap.parse_args(argv)
    names = questions(ap, a.only)
    episodes = 2 if a.smoke else a.episodes
    sets, seed = Validation.SETS, a.object_seed
    jobs = [
        (QUESTIONS[q], i, st, episodes, seed, a.smoke)
        for q in names
        for i in range(len(QUESTIONS[q]))
        for st in sets
    ]
    if a.workers == 1:
        results = [_records(j) for j in jobs]
    else:
        with ProcessPoolExecutor(a.workers) as pool:
            results = list(pool.map(_records, jobs))
    done = iter(results)
    paths = []
    for q in names:
        rows = QUESTIONS[q]
        recs = {(i, st): next(done) for i in range(len(rows)) for st in sets}
        paths.append(_report(a, q, rows, recs, episodes))
    return paths


def _report(a, only: str, rows: tuple, recs: dict, episodes: int) -> Path:
    """Write and print the file of question ``only`` (rows ``rows``, records ``recs`` keyed by
    row index and set) of the run with parsed options ``a``; its path."""
    from agents.scorer.train import Validation

    sets, seed = Validation.SETS, a.object_seed
    titles = [Validation.TITLES[st] for st in sets]
    cmd = "python -m experiments.refine_margin" + (" --smoke" if a.smoke else "")
    cmd += f" --only {only}" + (f" --object-seed {seed}" if seed != 1 else "")
    head = [f"success, {t}" for t in titles] + [f"margin ratio, {t}" for t in titles]
    head += [f"mean margin of successes (mm), {t}" for t in titles] + ["median ms"]
    lines = [
        "# The refined agent's margins, on validation episodes",
        "",
        f"Command: `{cmd}`; {episodes} episodes per set (`object_seed={seed}`), the committed "
        "seed-0 models" + (" (smoke: an untrained scorer, no actor)" if a.smoke else "") + ". "
        "Margin ratio: the mean per-episode ratio of the Exp. (5) margin to the privileged "
        "robust oracle's, on the episodes both cage (as in `experiments.compare`). "
        + (
            "The rule is in the module's docstring. "
            if only in RULES
            else "A diagnostic: it chooses nothing (see the module's docstring). "
        )
        + "Latency on the 2-core machine while other jobs may share it.",
        "",
        "| row | " + " | ".join(head) + " |",
        "|---|" + "---|" * len(head),
    ]
    for i, (label, _) in enumerate(rows):
        cells = [_cells(recs[(i, st)], recs[(0, st)]) for st in sets]
        lat = np.median([r.latency_s for st in sets for r in recs[(i, st)]]) * 1e3
        row = [c[0] for c in cells] + [c[1] for c in cells] + [c[2] for c in cells]
        lines.append(f"| {label} | " + " | ".join(row) + f" | {lat:.1f} |")
    if only in REFINEMENT_RULES:
        lines += ["", _verdict(recs, sets, hybrid=only != "rule")]
    if only == "paired":
        lines += _paired_lines(recs, sets)
    if only in STREAM_RULES:
        lines += ["", _fresh_verdict(recs, sets)]
    if only in SIGMA_RULES:
        lines += ["", _oracle_sigma_verdict(recs, sets, rows)]
    lines += ["", f"Load average when it finished: {os.getloadavg()[0]:.1f}."]
    name = "refine_margin" + (f"_{only}" if only != "diagnostic" and only != "rule" else "")
    name += "" if seed == 1 else f"_object_seed{seed}"
    path = write_lines(a, f"{name}.md", lines)
    print("\n".join(lines))
    return path


if __name__ == "__main__":
    main()
