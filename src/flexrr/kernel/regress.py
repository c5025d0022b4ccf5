"""Kernel construction by backward regression over a plan (Alg. 6 and 7, Theorem 6 of the thesis).

Kⁿ is the goal; Kⁱ is obtained from Kⁱ⁺¹ and step i (action aᵢ in
modality mᵢ):

* propositional part (Alg. 6, as Fikes' triangle tables read it):
  Kⁱ_prop = (Kⁱ⁺¹_prop ∖ add(aᵢ)) ∪ pre(aᵢ), *and* an atom that Kⁱ⁺¹ needs
  and aᵢ deletes (without adding it back: deletes apply before adds) cannot
  come from the state before aᵢ, so Kⁱ is impossible; symmetrically for an
  atom Kⁱ⁺¹ needs false that aᵢ adds, while one that aᵢ deletes is no longer
  required false. Alg. 6 as printed omits the delete case; without it the
  kernel would accept states from which the plan fails.
* numeric part (Alg. 7): Kⁱ_num = (Kⁱ⁺¹_num ⊕ eff(aᵢ, mᵢ)) ∪ pre(aᵢ, mᵢ),
  with ⊕ the substitution of :mod:`flexrr.kernel.substitute`, simplified by
  :mod:`flexrr.kernel.normal`. Besides the comparisons it carries the PDDL
  2.1 rule that an undefined value read by a condition or an effect makes an
  action inapplicable: the fluents whose undefined value in Sⁱ would make
  some remaining step fail (those a step reads, and those a later step needs
  that no assignment redefines before) and the divisions whose value must
  be defined.

The propositional part does not depend on modalities or numbers, so after a
reconfiguration (:func:`reconfigured`) only the numeric kernels up to the
last changed step are recomputed; after a replan the kernels are rebuilt
(:func:`compute_kernels`), and a patch put in front of a suffix
(:func:`prepend`) only regresses the patch.
"""

from __future__ import annotations

from dataclasses import replace

from flexrr.kernel.kernel import Comparison, Kernel, KernelSet, NumKernel, PropKernel
from flexrr.kernel.normal import simplify
from flexrr.kernel.substitute import assigned, compose, has_division, is_undefined, quotient, substitute
from flexrr.task.expr import EffectOp, Linear, NumExpr
from flexrr.task.features import refuse_compound
from flexrr.task.plan import Plan, Step
from flexrr.task.task import Goal, GroundAction, Task


def goal_kernel(task: Task, goal: Goal) -> Kernel:
    """Kⁿ: the goal itself, simplified (line 1 of Alg. 6 and 7)."""
    if goal.blocked:
        prop = PropKernel(frozenset(), frozenset(), f"the goal {goal.blocked[0]} cannot hold")
    elif goal.pos & goal.neg:
        atom = task.atoms[min(goal.pos & goal.neg)]
        prop = PropKernel(frozenset(), frozenset(), f"the goal needs {atom} both true and false")
    else:
        prop = PropKernel(goal.pos, goal.neg)
    comparisons = [Comparison(c.expr, c.op, None, c.text) for c in goal.numeric]
    kept, reason = simplify(comparisons, task.tolerance)
    if reason is not None:
        return Kernel(prop, NumKernel((), impossible=reason))
    defined: set[int] = set()
    for c in goal.numeric:
        defined |= c.expr.fluents()
    return Kernel(prop, NumKernel(kept, tuple(sorted(defined))))


def regress_prop(task: Task, kernel: PropKernel, action: GroundAction, index: int) -> PropKernel:
    """Kⁱ_prop from Kⁱ⁺¹_prop and the action of step ``index`` (Alg. 6, with delete effects)."""
    if action.blocked:
        return PropKernel(
            frozenset(), frozenset(), f"step {index} {action.name} cannot run: {action.blocked[0]}"
        )
    if kernel.impossible is not None:
        return kernel
    lost = (kernel.pos & action.delete) - action.add
    if lost:
        return PropKernel(
            frozenset(),
            frozenset(),
            f"step {index} {action.name} deletes {task.atoms[min(lost)]}, which a later step or the goal needs",
        )
    gained = kernel.neg & action.add
    if gained:
        return PropKernel(
            frozenset(),
            frozenset(),
            f"step {index} {action.name} adds {task.atoms[min(gained)]}, which a later step or the goal "
            "needs false",
        )
    pos = (kernel.pos - action.add) | action.pre_pos
    neg = (kernel.neg - action.delete) | action.pre_neg
    both = pos & neg
    if both:
        return PropKernel(
            frozenset(),
            frozenset(),
            f"before step {index} {action.name}, {task.atoms[min(both)]} would have to be both true and false",
        )
    return PropKernel(pos, neg)


def regress_num(task: Task, kernel: NumKernel, step: Step, index: int) -> NumKernel:
    """Kⁱ_num from Kⁱ⁺¹_num and step ``index`` in its modality (Alg. 7: ⊕ the effects, ∪ the preconditions)."""
    modality = step.modality
    if modality.blocked:
        return NumKernel((), impossible=f"step {index} {step.text()} cannot run: {modality.blocked[0]}")
    if kernel.impossible is not None:
        return kernel
    effects = modality.effects
    sigma = compose(effects)
    comparisons = [Comparison(c.expr, c.op, index, c.text) for c in modality.preconditions]
    for c in kernel.comparisons:
        e = substitute(c.expr, sigma)
        comparisons.append(c if e is c.expr else Comparison(e, c.op, c.origin, c.text))
    kept, reason = simplify(comparisons, task.tolerance)
    if reason is not None:
        return NumKernel((), impossible=reason)
    # What must be defined before the step: what it reads, and what later steps need that it does not assign.
    redefined = assigned(effects)
    defined: set[int] = set()
    for pre in modality.preconditions:
        defined |= pre.expr.fluents()
    for eff in effects:
        defined |= eff.expr.fluents()
        if eff.op != EffectOp.ASSIGN:  # PDDL 2.1: only assign may change an undefined fluent
            defined.add(eff.target)
    defined.update(f for f in kernel.defined if f not in redefined)
    # Divisions: each right-hand side, each needed fluent's new value, each later division, must be defined.
    candidates: list[NumExpr] = [eff.expr for eff in effects if has_division(eff.expr)]
    # a scale-down by zero cannot run (SPEC §3): 1 / rhs must be defined, which is rhs ≠ 0
    candidates.extend(quotient(Linear(1.0), eff.expr) for eff in effects if eff.op == EffectOp.SCALE_DOWN)
    candidates.extend(sigma[f] for f in kernel.defined if f in sigma)
    candidates.extend(substitute(d, sigma) for d in kernel.defined_exprs)
    exprs: list[NumExpr] = []
    for d in candidates:
        if is_undefined(d):
            return NumKernel(
                (),
                impossible=f"step {index} {step.text()} makes a value that a later step or the goal reads "
                "undefined (a division by zero)",
            )
        if has_division(d) and d not in exprs:
            exprs.append(d)
    return NumKernel(kept, tuple(sorted(defined)), tuple(exprs))


def regress(task: Task, kernel: Kernel, step: Step, index: int) -> Kernel:
    """Kⁱ from Kⁱ⁺¹ and step ``index`` (one iteration of Alg. 6 and 7)."""
    return Kernel(
        regress_prop(task, kernel.prop, step.action, index), regress_num(task, kernel.num, step, index)
    )


def compute_kernels(task: Task, plan: Plan, goal: Goal | None = None) -> KernelSet:
    """K⁰ … Kⁿ of ``plan`` with its modalities for ``goal`` (default: the task's goal); O(n·|K|)."""
    refuse_compound(task, plan, "Kernel regression", goal)
    wanted = task.goal if goal is None else goal
    kernel = goal_kernel(task, wanted)
    out = [kernel]
    for index in range(len(plan) - 1, -1, -1):
        kernel = regress(task, kernel, plan[index], index)
        out.append(kernel)
    out.reverse()
    return KernelSet(task, plan, wanted, tuple(out))


def reconfigured(kernels: KernelSet, plan: Plan) -> KernelSet:
    """The kernels of ``plan``, the same actions as ``kernels.plan`` with some modalities changed (§8.4.1).

    Only the numeric kernels K⁰ … Kʲ are recomputed, j the last changed
    step: the propositional part does not depend on modalities, and the
    kernels after j do not depend on the steps before them.
    """
    old = kernels.plan
    if len(plan) != len(old) or any(a.action.name != b.action.name for a, b in zip(plan, old, strict=True)):
        raise ValueError("not a reconfiguration of the kernels' plan (other actions): rebuild the kernels")
    changed = [
        i for i, (a, b) in enumerate(zip(plan, old, strict=True)) if a.modality.name != b.modality.name
    ]
    task = kernels.task
    out = list(kernels.kernels)
    if changed:
        for index in range(max(changed), -1, -1):
            out[index] = Kernel(out[index].prop, regress_num(task, out[index + 1].num, plan[index], index))
    return KernelSet(task, plan, kernels.goal, tuple(out))


def _shifted(kernel: Kernel, shift: int) -> Kernel:
    if shift == 0:
        return kernel
    comparisons = tuple(
        c if c.origin is None else replace(c, origin=c.origin + shift) for c in kernel.num.comparisons
    )
    return Kernel(kernel.prop, replace(kernel.num, comparisons=comparisons))


def prepend(kernels: KernelSet, patch: Plan, start: int) -> KernelSet:
    """The kernels of ``patch + kernels.plan[start:]``, regressing only the patch (§8.4.3)."""
    if not 0 <= start <= len(kernels.plan):
        raise ValueError(f"step {start} is outside the plan (0..{len(kernels.plan)})")
    task = kernels.task
    plan = tuple(patch) + kernels.plan[start:]
    tail = kernels.kernels[start:]
    if any(k.impossible is not None for k in tail):  # the reasons name steps of the old plan
        return compute_kernels(task, plan, kernels.goal)
    shift = len(patch) - start
    head: list[Kernel] = []
    kernel = _shifted(tail[0], shift)
    for index in range(len(patch) - 1, -1, -1):
        kernel = regress(task, kernel, patch[index], index)
        head.append(kernel)
    head.reverse()
    return KernelSet(task, plan, kernels.goal, (*head, *(_shifted(k, shift) for k in tail)))
