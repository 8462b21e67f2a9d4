"""``polhom features``, ``grammar check``, ``rules``, ``abstract``, ``verify``, ``inspect`` and ``skills``: features, rules, general policies and the store.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

from .._text import counted
from ..exceptions import ParameterError, TaskError
from .arguments import _ints

def _share(value: float | None) -> str:
    """A precision as the CLI prints it; ``n/a`` where nothing was there to count."""
    return "n/a" if value is None else f"{value:.3f}"


def _grammar_for(args, metas) -> tuple[str, str]:
    """``--grammar``, or the shipped grammar of the policies' task (their graph attributes); (grammar, why) for the report."""
    from ..domain.registry import domain_grammar
    if args.grammar is not None:
        return args.grammar, ""
    kinds = sorted({(m.get("task") or {}).get("kind", "?") for m in metas})
    names = sorted({domain_grammar(m) or "" for m in metas})
    if len(names) != 1 or not names[0]:
        from ..features import list_grammars
        raise TaskError(f"--grammar: no shipped grammar is the default for policies of task {', '.join(kinds)}; "
                        f"give --grammar (a .grammar file, or one of {', '.join(list_grammars())}); "
                        f"polhom grammar init POLICY... --out FILE writes a starting one from the policies' attributes")
    return names[0], f" (for the {'/'.join(kinds)} task; --grammar to choose)"


def _cmd_features(args) -> int:
    from ..experiments.showcase import grammar_goal, grammar_on_world
    from ..features import load_grammar
    x, y, o, *f = _ints(args.state, "--state", (3, 4))
    gx, gy, *gf = _ints(args.goal, "--goal", (2, 3))
    g = load_grammar(args.grammar)           # once, for the goal binding and the features
    goal = grammar_goal(g, gx, gy, gf[0] if gf else 0, world=args.world)
    g, world, obs, space = grammar_on_world(g, args.world, goal)
    s = world.state_id(x, y, o, f[0] if f else 0)
    row = space.transform(obs)[s]
    feats = [{"name": ft.name, "expression": str(ft.expr), "text": ft.text, "kind": ft.kind,
              "value": bool(v) if ft.kind == "boolean" else (int(v) if float(v).is_integer() else float(v))}
             for ft, v in zip(space.features_, row)]
    if args.json:
        print(json.dumps({"grammar": g.name, "world": world.grid.name, "state": [x, y, o] + f, "goal": goal,
                          "features": feats}, indent=1))
        return 0
    print(f"grammar {g.name}, world {world.grid.name}, state ({x}, {y}, {o}), goal ({gx}, {gy}): {counted(len(feats), 'feature')}")
    width = max(len(ft["name"]) for ft in feats)
    for ft in feats:
        print(f"{ft['name']:<{width}}  = {str(ft['value']):>6}    {ft['text'] if ft['text'] != ft['name'] else ''}")
    return 0


def _cmd_grammar_check(args) -> int:
    from ..features import FeatureSpace, graph_observations, load_grammar
    from ..features.observe import require_attributes
    given = [f for f in ("world", "policy", "attributes") if getattr(args, f)]
    if len(given) > 1:
        raise TaskError(f"--{given[0]}, --{given[1]}: give one of --world, --policy and --attributes")
    if args.attributes:
        g = load_grammar(args.file)
        names = [a.strip() for a in args.attributes.split(",") if a.strip()]
        require_attributes(g, names, "--attributes")
        print(f"{g.source}: grammar {g.name} is valid and reads only the given attributes "
              f"({', '.join(g.raw_attributes())})")
        return 0
    if args.policy:
        from ..policy import load_policy
        g = load_grammar(args.file)
        obs = graph_observations(load_policy(args.policy))
        require_attributes(g, obs, f"the policy {args.policy}")
        space = FeatureSpace(g).fit(obs)
        on, n = args.policy, len(next(iter(obs.values())))
    else:
        from ..exceptions import GrammarError
        from ..experiments.showcase import grammar_on_world
        try:
            g, world, obs, space = grammar_on_world(args.file, args.world)
        except GrammarError as exc:
            if args.world is not None or "which the observations do not supply" not in str(exc):
                raise
            raise GrammarError(f"{exc}; a grammar of another domain is checked against a policy of it (--policy FILE) "
                               f"or its attribute names (--attributes A,B,...)") from None
        on, n = world.grid.name, world.n_states
    report = {"grammar": g.name, "title": g.title, "source": g.source,
              "sorts": {s.name: s.kind for s in g.sorts.values()},
              "attributes": {a.name: {"sort": a.sort, "raw": list(a.raw)} for a in g.attributes.values()},
              "operators": {o.name: f"({', '.join(o.args)}) -> {o.result}" for o in g.operators.values()},
              "rules": {r.name: r.sort for r in g.rules.values()}, "features_from": g.features, "limits": g.limits,
              "names": list(g.names), "world": on, "states": n,
              "candidates": space.n_candidates_, "dropped": space.dropped_, "features": len(space.features_)}
    if args.json:
        print(json.dumps(report, indent=1))
        return 0
    print(f"{g.source}: grammar {g.name} is valid")
    print(f"  sorts: {', '.join(f'{k} ({v})' for k, v in report['sorts'].items())}")
    print(f"  attributes: {', '.join(report['attributes'])}")
    print(f"  operators: {', '.join(f'{k}{v}' for k, v in report['operators'].items())}")
    print(f"  rules: {', '.join(report['rules'])}; features from {', '.join(g.features)}")
    print(f"  limits: {', '.join(f'{k} {v}' for k, v in g.limits.items())}")
    print(f"  on the {n} states of {on}: {space.n_candidates_} distinct expressions, "
          f"{space.dropped_['duplicate']} duplicate and {space.dropped_['constant']} constant dropped, "
          f"{counted(len(space.features_), 'feature')}")
    return 0


def _cmd_grammar_init(args) -> int:
    from .._io import atomic_write_text
    from ..features import FeatureSpace, graph_observations, parse_grammar
    from ..features.starter import starter_grammar
    from ..policy import load_policy
    out = Path(args.out)
    if out.exists() and not args.replace:
        raise TaskError(f"--out: {out} exists; give --replace to write over it, or another file")
    graphs = [load_policy(p) for p in args.policies]
    name = args.name
    if name is None:                      # the file's stem, as an identifier
        name = re.sub(r"\W", "_", out.stem) or "starter"
        name = "g_" + name if name[0].isdigit() else name
    try:
        text = starter_grammar(graphs, name=name)
    except ParameterError as exc:
        raise ParameterError(str(exc).replace("graphs:", "policies:", 1).replace("name:", "--name:", 1)) from None
    atomic_write_text(out, text)
    space = FeatureSpace(parse_grammar(text, source=str(out))).fit(graph_observations(graphs[0]))
    print(f"{out}: grammar {name}, {counted(len(space.features_), 'feature')} on the "
          f"{graphs[0].number_of_nodes()} states of {args.policies[0]}; edit it, then "
          f"polhom abstract {' '.join(args.policies[:2])}{' ...' if len(args.policies) > 2 else ''} --grammar {out}")
    return 0


def _cmd_rules_induce(args) -> int:
    from ..policy import load_policy
    from ..rules import save_ruleset
    from ..rules.actions import action_rules

    graph = load_policy(args.policy)
    grammar, why = _grammar_for(args, [graph.graph])
    res = action_rules(graph, grammar=grammar, seed=args.seed, dnf=args.dnf)
    save_ruleset(res.ruleset, args.out)
    report = res.report
    if args.json:
        print(json.dumps({"out": args.out, "grammar": grammar, "features": res.features, "rules": report}, indent=1))
    else:
        for r in report:
            flag = "" if r["consistent"] or args.dnf else "  (one conjunction does not cover them all: --dnf writes the union of the tree's rules)"
            print(f"{r['id']} ({r['positives']} states): {r['rule']}{flag}")
        print(f"wrote {args.out}: grammar {grammar}{why}")
    return 0


def _cmd_rules_export(args) -> int:
    from .._io import read_json
    from ..exceptions import SkillFormatError
    from ..rules import export_ruleset, ruleset_from_json

    data = read_json(args.file, SkillFormatError)
    if isinstance(data, dict) and data.get("schema") == "polhom_logic.skill":   # a general policy: its rules
        data = data.get("rules")
        source = f"{args.file}: $.rules"
    else:
        source = args.file
    sys.stdout.write(export_ruleset(ruleset_from_json(data, source=source), args.format))
    return 0


def _cmd_abstract(args) -> int:
    from . import cli_words
    from ..abstraction import abstract_policies, prepare, save_skill, verify_homomorphism

    bases = prepare(args.policies)
    grammar, why = _grammar_for(args, [{k: v for k, v in b.info.items() if v is not None} for b in bases])
    lattice = None
    if args.depth is not None and args.score == "utility":
        from ..utility import abstract_lattice
        lattice = abstract_lattice(bases, grammar=grammar, epsilon=args.epsilon, seed=args.seed,
                                   trajectories=args.trajectories, depth=args.depth, max_states=args.max_states,
                                   allow_unconverged=args.allow_unconverged, jobs=args.jobs,
                                   backend=args.backend, scheduler=args.scheduler)
        general, res, seconds = lattice.general, lattice.searches["top"], lattice.seconds
    else:
        scorer = None
        if args.score == "utility":
            from ..utility import UtilityGain, sample_tasks
            scorer = UtilityGain(sample_tasks(bases, args.trajectories, seed=args.seed))
        res = abstract_policies(bases, grammar=grammar, epsilon=args.epsilon, seed=args.seed,
                                max_states=args.max_states, scorer=scorer, allow_unconverged=args.allow_unconverged)
        general, seconds = res.general, res.seconds
    stem = Path(args.out).stem
    general.name = stem if re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}", stem) else ""
    save_skill(general, args.out)
    if args.regions:
        from ..plots import save_region_plot
        save_region_plot(general, args.regions)
    rep = verify_homomorphism(general, args.policies, allow_unconverged=args.allow_unconverged)
    summary = {"out": args.out, "abstract_states": len(general.states), "seconds": round(seconds, 3),
               "grammar": grammar, "score": "utility" if lattice is not None else args.score, "stopped": res.stopped,
               "maximal_subsets": res.maximal_subsets, "coverage": general.coverage(),
               "verified": rep.ok, "violations": rep.counts(), "rule_precision": rep.rule_precision,
               "unconverged": general.search.get("unconverged", [])}
    if lattice is not None:
        g = general.lattice()
        summary["lattice"] = [{"node": n, "level": d["level"], "policies": d["policies"], "abstract_states": d["abstract_states"],
                               "gain": d["gain"]} for n, d in g.nodes(data=True)]
        summary["lattice_dropped"] = lattice.dropped
        sizes = [len(r.in_play) for n, r in lattice.searches.items() if n != "top"]
        summary["lattice_searches"] = {"total": len(lattice.searches), "top": 1,
                                       "subsets": sum(1 for k in sizes if k > 1), "single_policies": sizes.count(1)}
    if args.json:
        print(json.dumps(summary, indent=1))
        return 0
    print(f"{args.out}: {counted(len(general.states), 'abstract state')} in {seconds:.2f} s, grammar {grammar}{why}; "
          f"stopped: {cli_words(res.stopped)}")
    for c in summary["coverage"]:
        print(f"  {c['policy']}: {c['mapped']} of {c['live_states']} states covered ({100 * c['share']:.1f}%)")
    if res.maximal_subsets:
        print("  maximal subsets that could go on: " + "; ".join(", ".join(s) for s in res.maximal_subsets))
    for row in summary.get("lattice", [])[1:]:
        print(f"  lattice node {row['node']} (level {row['level']}): {counted(row['abstract_states'], 'abstract state')} over "
              f"{', '.join(row['policies'])}; utility gain {row['gain']:.4f}")
    if summary.get("lattice_dropped"):
        because = {"utility": "by utility", "empty": "adding no abstract state", "unsafe": "as unsafe"}
        groups = {}
        for n in summary["lattice_dropped"]:
            groups.setdefault(lattice.why_dropped.get(n, "utility"), []).append(n)
        print("  dropped " + "; ".join(f"{because.get(k, k)}: {', '.join(v)}" for k, v in groups.items()))
    if lattice is not None:
        done = summary["lattice_searches"]
        print(f"  lattice: {counted(len(summary['lattice']), 'node')} kept of {counted(done['total'], 'search', 'searches')} "
              f"(the top, {counted(done['subsets'], 'policy subset')}, {counted(done['single_policies'], 'single policy', 'single policies')})")
    if lattice is None and args.depth is not None:
        print("  no lattice: --score coverage gives one general policy (a lattice keeps its nodes by utility)")
    if summary["unconverged"]:
        print(f"  WARNING: used policies that did not converge: {', '.join(summary['unconverged'])}")
    print(f"  verifier: {'no violation' if rep.ok else rep.counts()}; rule precision {_share(rep.rule_precision)}")
    return 0


def _cmd_verify(args) -> int:
    from ..abstraction import load_skill, transfer_agreement, verify_homomorphism

    if args.transfer:
        if args.epsilon is not None or args.allow_unconverged:
            raise TaskError(f"--{'epsilon' if args.epsilon is not None else 'allow-unconverged'}: only for checking "
                            f"the skill's own policies, not with --transfer")
        rows = transfer_agreement(load_skill(args.skill), args.policies)
        if args.json:
            print(json.dumps(rows, indent=1))
            return 0
        for r in rows:
            share = "" if r["agreement"] is None else f", acts as the policy at {r['agree']} ({r['agreement']:.1%})"
            print(f"{r['policy']}: the skill decides at {r['decided']} of {r['live_states']} live states "
                  f"({r['availability']:.1%}){share}")
        return 0
    rep = verify_homomorphism(load_skill(args.skill), args.policies, epsilon=args.epsilon,
                              allow_unconverged=args.allow_unconverged)
    if args.json:
        print(json.dumps(rep.to_dict(), indent=1))
    else:
        for v in rep.violations:
            print(v)
        over = f" over {rep.nodes} lattice nodes (a state counts once per node that maps it)" if rep.nodes > 1 else ""
        print(f"{'OK' if rep.ok else 'VIOLATED'}: {rep.checked_states} mapped states checked{over}, "
              f"violations {rep.counts()}, rule precision {_share(rep.rule_precision)} "
              f"({rep.precision_correct}/{rep.precision_total})")
        if rep.execution_precision is not None:
            print(f"lattice as options run it: options act as the policies at {rep.execution_precision:.1%} of the "
                  f"{rep.executed_total} states where it decides ({rep.executed_correct}/{rep.executed_total})")
    return 0 if rep.ok else 1


def _cmd_inspect(args) -> int:
    from ..abstraction import load_skill
    from ..abstraction.tables import abstract_state_table, trajectory_table

    gp = load_skill(args.skill)
    if args.trajectory:
        from ..policy import load_policy
        from ..domain.mdp import parse_binding
        from ..policy import state_where
        graph = load_policy(args.trajectory)
        grid = "x" in graph.nodes[0] and "o" in graph.nodes[0]         # a start given as X,Y,O
        if args.start is not None and "=" in args.start:
            start = state_where(graph, parse_binding(args.start, "--start"))
        elif grid:
            x, y, o, *f = _ints(args.start or "6,5,0", "--start", (3, 4))
            try:
                start = state_where(graph, {"x": x, "y": y, "o": o, "floor": f[0] if f else 0})
            except ParameterError:
                raise TaskError(f"--start: ({x}, {y}, {o}) is not a state of {args.trajectory}") from None
        elif args.start is None:
            start = next(s for s in sorted(graph.nodes) if graph.nodes[s]["initiation"])
        else:
            raise TaskError(f"--start: {args.trajectory} is not a grid world's policy; give NAME=VALUE[,...] of its "
                            f"attributes, got {args.start!r}")
        print(trajectory_table(gp, graph, start, seed=args.seed))
        return 0
    try:                                # an unknown node is refused before anything prints
        shown = gp if args.node is None else gp.node(args.node)
    except ParameterError as exc:
        raise ParameterError(f"--{exc}") from None
    if gp.levels and args.format == "text":
        g = gp.lattice()
        print(f"lattice of {len(g)} general policies (most general first):")
        for n, d in g.nodes(data=True):
            gain = "" if d["gain"] is None else f", utility gain {d['gain']:.4f}"
            print(f"  {'  ' * d['level']}{n} (level {d['level']}): {d['abstract_states']} abstract states "
                  f"({d['added']} its own) over {', '.join(d['policies'])}{gain}")
        print()
    print(abstract_state_table(shown, args.format))
    return 0


def _cmd_skills(args) -> int:
    from ..memory import SkillStore

    store = SkillStore(args.store, create=args.skills_command == "add")
    if args.skills_command == "choose":
        from ..utility import choose_action_set
        aset = choose_action_set(store, args.policies, trajectories=args.trajectories, seed=args.seed, boost=args.boost)
        if args.json:
            print(json.dumps(aset.to_dict(), indent=1))
            return 0
        print(f"action set for {counted(len(aset.history), 'task')}: primitive actions"
              + "".join(f" + {n}" for n in aset.chosen) + f"  (utility {aset.utility.value:.4f} ± {aset.utility.stderr:.4f})")
        for n in aset.chosen:
            print(f"  {n:<20} incremental utility {aset.gains[n]:+.4f}  exploration weight {aset.weights[n]:.3f}")
        for n, g in aset.rejected.items():
            print(f"  {n:<20} left out: incremental utility {g:+.4f}")
        return 0
    if args.skills_command == "check":
        report = store.check(repair=args.repair)
        if args.json:
            print(json.dumps({**report, "repaired": args.repair}, indent=1))
        else:
            for kind, paths in report.items():
                for p in paths:
                    fixed = " (deleted)" if args.repair and kind in ("orphans", "temporary") else ""
                    print(f"{kind[:-1] if kind.endswith('s') else kind}: {p}{fixed}")
            if not any(report.values()):
                print(f"{args.store}: {counted(len(store.names()), 'skill')}, nothing to repair")
        return 1 if report["missing"] or report["mismatched"] else 0
    if args.skills_command == "add":
        name = args.name or Path(args.skill).stem
        store.add(name, args.skill, replace=args.replace)
        print(f"{args.store}: added {name}")
    elif args.skills_command == "remove":
        store.remove(args.name)
        print(f"{args.store}: removed {args.name}")
    elif args.skills_command == "show":
        gp = store.load(args.name)
        info = store.info(args.name)
        if args.json:
            print(json.dumps({"name": args.name, **info, "states": [
                {"id": b.id, "action": b.action, "rule": str(gp.ruleset.rules[b.id])} for b in gp.states]}, indent=1))
        else:
            print(f"{args.name}: {counted(info['abstract_states'], 'abstract state')}, grammar {info['grammar']}, "
                  f"epsilon {info['epsilon']}, from {', '.join(info['policies'])}")
            for b in gp.states:
                print(f"{b.id:>5}  {b.action or 'goal':<10}  {gp.ruleset.rules[b.id]}")
    elif args.skills_command == "concepts":
        concepts = store.concepts()
        if args.json:
            print(json.dumps(concepts, indent=1))
        else:
            for name, c in concepts.items():
                skills = sorted({u[0] for u in c["used_by"]})
                print(f"{name:<14} {c['kind']:<8} used {len(c['used_by'])}x in {', '.join(skills)}    {c['text']}")
    else:
        rows = [{"name": n, **store.info(n)} for n in store.names()]
        if args.json:
            print(json.dumps(rows, indent=1))
        else:
            for r in rows:
                print(f"{r['name']:<20} {counted(r['abstract_states'], 'abstract state'):>19}  grammar {r['grammar']}  "
                      f"epsilon {r['epsilon']}  from {counted(len(r['policies']), 'policy')}")
    return 0
