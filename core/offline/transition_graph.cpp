#include "core/offline/transition_graph.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <optional>

#include "core/offline/walk_tuning.h"
#include "core/runtime/playback_params.h"
#include "core/offline/way_back.h"

namespace motex {

namespace {

// The judge's KS target (README "Quality"): a way back whose loop plays within it needs no retrace.
constexpr double kWayBackKsTarget = 0.2;

struct Candidate {
    float cost;
    uint32_t from, match;
};

}   // namespace

TransitionGraph select_transitions(const FrameView& src, const CostMatrix& cost, const TransitionParams& params,
                                   const MorphLimits& limits, const ProgressFn& progress) {
    const uint32_t n = src.frame_count;
    TransitionGraph g;
    const float spacing = params.spacing > 0 ? params.spacing : std::max(2.0f, float(n) / 12.0f);
    const float min_jump = params.min_jump > 0 ? params.min_jump : std::max(2.0f, float(n) / 15.0f);
    const size_t max_choices = size_t(std::max(1, params.max_choices));
    // A jump back closes a loop of (from - match) frames; short loops make monotonous playback
    // (and, at a forced exit, playback stuck in them), so backward jumps must span min_cycle.
    const float min_cycle = std::max(2.0f * min_jump, float(n) / 4.0f);
    auto allowed = [&](uint32_t from, uint32_t match) {
        return float(match) >= float(from) + min_jump || float(match) <= float(from) - min_cycle;
    };

    // 1. Candidates: the cheapest matches of each row, kept apart so one row offers distinct jumps
    //    (clips without repeating poses have no local minima away from the diagonal).
    const size_t per_row = 6;
    std::vector<Candidate> cands, row;
    for (uint32_t a = 1; a < n; ++a) {
        row.clear();
        for (uint32_t b = 0; b + 2 < n; ++b)
            if (allowed(a, b)) row.push_back({cost(a, b), a, b});
        std::sort(row.begin(), row.end(), [](const Candidate& x, const Candidate& y) {
            return x.cost != y.cost ? x.cost < y.cost : x.match < y.match;
        });
        size_t taken = 0;
        const size_t first = cands.size();
        for (const Candidate& c : row) {
            if (taken == per_row) break;
            bool apart = true;
            for (size_t k = first; k < cands.size() && apart; ++k)
                apart = std::fabs(float(cands[k].match) - float(c.match)) >= spacing / 2;
            if (!apart) continue;
            cands.push_back(c);
            ++taken;
        }
    }
    std::sort(cands.begin(), cands.end(), [](const Candidate& x, const Candidate& y) {
        return x.cost != y.cost ? x.cost < y.cost : x.from != y.from ? x.from < y.from : x.match < y.match;
    });

    std::map<uint32_t, std::vector<Transition>> at;   // location -> choices
    auto near_location = [&](uint32_t a) {
        auto it = at.lower_bound(uint32_t(std::max(0.0f, float(a) - spacing + 1)));
        return it != at.end() && float(it->first) < float(a) + spacing;
    };
    auto distinct_landing = [&](const std::vector<Transition>& choices, uint32_t landing) {
        for (const Transition& t : choices)
            if (std::fabs(float(t.landing) - float(landing)) < spacing / 2) return false;
        return true;
    };
    auto accept = [&](const MorphPlan& p) {
        Transition t = p.transition;
        t.weight = 1.0f / ((1.0f + t.cost) * float(t.steps));   // short ones: more source, less morph
        at[t.from].push_back(t);
    };

    // 2 + 3. Greedy cheapest first, with spacing; plan the ones that fit.
    const size_t budget = size_t(8.0f * float(n) / spacing) + 64;
    const bool looping = plays_as_loop(src);
    // In a loop, a jump forward to near the end is also a short circle through the wrap.
    auto short_circle = [&](uint32_t from, uint32_t landing) {
        if (landing < from) return float(from - landing) < min_cycle;
        return looping && float(n - landing + from) < min_cycle;
    };
    size_t planned = 0;
    std::vector<Transition> reserve;   // forward jumps set aside, for walks that lack randomness
    for (size_t i = 0; i < cands.size() && planned < budget; ++i) {
        const Candidate& c = cands[i];
        auto it = at.find(c.from);
        if (it != at.end()) {
            if (it->second.size() >= max_choices) continue;
        } else {
            if (params.max_locations > 0 && at.size() >= size_t(params.max_locations)) continue;
            if (near_location(c.from)) continue;
        }
        MorphPlan p = plan_matched(src, c.from, c.match, params.mode, limits);
        ++planned;
        if (!p.within_limits) {
            ++g.rejected;
            continue;
        }
        p.transition.cost = c.cost;
        // A long morph lands `steps` frames after its match: a jump back must still close a loop
        // of min_cycle frames from its landing, or playback circles there (stuck endings).
        if (short_circle(c.from, p.transition.landing)) continue;
        // A jump forward that synthesizes about as many frames as it skips only replaces source
        // with morph: playing on is better.
        if (p.transition.landing > c.from && 2u * p.transition.steps > p.transition.landing - c.from) {
            if (it == at.end()) reserve.push_back(p.transition);
            continue;
        }
        if (it != at.end() && !distinct_landing(it->second, p.transition.landing)) continue;
        accept(p);
        if (progress && !progress("transitions", double(planned), double(budget))) throw Cancelled();
    }

    // 4a. A way out of the last frame: a direct wrap for loops; for one-shots, ways back to the
    //     first half of the clip (a long morph at the source's tempo if needed), never a circle
    //     near the end. Up to max_choices of them, so passes through the clip do not repeat.
    auto best_of = [&](auto&& tries) {
        MorphPlan best;
        bool have = false;
        for (auto& p : tries) {
            ++planned;
            if (p.within_limits) return std::make_pair(p, true);
            if (!have || p.max_accel < best.max_accel) best = p, have = true;
        }
        return std::make_pair(best, false);
    };
    const uint32_t last = n - 1;
    std::optional<Transition> back_to_start;
    {
        std::vector<MorphPlan> tries;
        tries.push_back(plan_to(src, last, 0, params.mode, limits));
        tries.back().transition.cost = cost(last, 0);
        // A loop wraps directly (a cut, or the short spline its own motion allows).
        g.loop = plays_as_loop(src) && tries.back().within_limits && tries.back().transition.steps <= 2;
        if (!g.loop) {
            MorphLimits far = limits;   // the way back may be long: at the source's tempo, not squeezed
            // Long enough for the end-to-start distance at a third of the source's mean speed.
            const float gap = mean_step_length(src.frame(last), src.frame(0), src.vertex_count);
            const float pace = std::max(limits.typical_speed, limits.speed_floor);
            const double need = pace > 0 ? 3.0 * gap / pace : 0.0;
            // Never past max_record_steps (core/runtime/playback_params.h), the bound MotionTexture::open checks.
            far.max_steps = uint16_t(std::clamp<double>(std::max<double>(limits.max_steps, need), 1,
                                                        std::min<uint32_t>({1000, 2 * n, 4u * limits.max_steps})));
            const uint32_t half = std::max<uint32_t>(1, n / 2);
            if (!tries.back().within_limits) {
                tries.push_back(plan_to(src, last, 0, params.mode, far));
                tries.back().transition.cost = cost(last, 0);
            }
            row.clear();
            for (uint32_t b = 0; b + 2 < n && b < half; ++b) row.push_back({cost(last, b), last, b});
            std::sort(row.begin(), row.end(), [](auto& x, auto& y) { return x.cost < y.cost; });
            // Landings spread over the first half: how source-like the loop plays depends on
            // the landing more than on its cost (core/offline/way_back.h).
            const uint32_t stride = std::max<uint32_t>(1, half / 12);
            for (uint32_t e = stride; e < half && e + 2 < n; e += stride) {
                tries.push_back(plan_to(src, last, e, params.mode, far));
                tries.back().transition.cost = cost(last, e);
            }
            // Retracing the source backwards to the same landings (and to frame 0): frames that
            // accelerate and move like the source's, where a long spline barely accelerates.
            // The ranking below keeps one only where its loop plays more like the source.
            MorphLimits whole = far;   // a retrace is as long as the stretch it replays: up to the record bound
            whole.max_steps = max_record_steps(limits.max_steps, n);
            for (uint32_t e = 0; e < half && e + 2 < n; e += stride) {
                MorphPlan p = plan_retrace(src, last, e, whole);
                if (p.transition.kind != TransitionKind::Retrace) continue;   // too long to measure
                p.transition.cost = cost(last, e);
                tries.push_back(p);
            }
            for (size_t i = 0; i < row.size() && i < 4; ++i) {
                if (row[i].match > 0) {
                    tries.push_back(plan_to(src, last, row[i].match, params.mode, far));
                    tries.back().transition.cost = row[i].cost;
                }
                MorphPlan p = plan_matched(src, last, row[i].match, params.mode, far);
                if (p.transition.landing > half || p.transition.steps == 0) continue;
                p.transition.cost = row[i].cost;
                tries.push_back(p);
            }
            // Prefer the smooth ones, then the loop whose accelerations and speeds are most like
            // the source's (a long spline's frames accelerate less than any source step; how
            // much less depends on the landing), then the least synthesized share of a pass.
            auto share = [&](const MorphPlan& p) {
                return double(p.transition.steps) / double(p.transition.steps + last - p.transition.landing);
            };
            const SourceSteps source_steps = sorted_source_steps(src);
            std::vector<std::pair<double, size_t>> order;
            for (size_t i = 0; i < tries.size(); ++i)
                order.push_back({tries[i].within_limits ? loop_ks(src, tries[i].transition, source_steps) : 2.0, i});
            std::stable_sort(order.begin(), order.end(), [&](const auto& x, const auto& y) {
                const double kx = std::round(x.first * 50), ky = std::round(y.first * 50);   // 0.02 apart
                return kx != ky ? kx < ky : share(tries[x.second]) < share(tries[y.second]);
            });
            // A retrace synthesizes a whole pass played backwards: only where no other way
            // back closes a loop within the judge's KS target does it compete for the exits.
            double best_other = 2.0;
            for (const auto& [ks, i] : order)
                if (tries[i].transition.kind != TransitionKind::Retrace) best_other = std::min(best_other, ks);
            const bool retraces_compete = best_other > kWayBackKsTarget;
            std::vector<MorphPlan> sorted;
            for (const auto& [ks, i] : order) sorted.push_back(tries[i]);
            tries.swap(sorted);
            planned += tries.size();
            std::vector<Transition> exits;
            for (const MorphPlan& p : tries) {
                if (!p.within_limits || exits.size() >= max_choices) continue;
                if (p.transition.kind == TransitionKind::Retrace && !retraces_compete) continue;
                bool distinct = true;
                for (const Transition& t : exits)
                    distinct &= std::fabs(float(t.landing) - float(p.transition.landing)) >= spacing / 2;
                if (!distinct) continue;
                exits.push_back(p.transition);
                exits.back().weight = 1.0f / ((1.0f + p.transition.cost) * float(p.transition.steps));
            }
            // The most source-like way back to the start itself (a retrace too): kept in case
            // no other way into frame 0 fits (4b), or the opening would never play.
            for (const MorphPlan& p : tries)
                if (p.within_limits && p.transition.landing <= 1) {
                    back_to_start = p.transition;
                    back_to_start->weight = 1.0f / ((1.0f + p.transition.cost) * float(p.transition.steps));
                    break;
                }
            at.erase(last);
            if (exits.empty()) {
                auto [p, fit] = best_of(tries);
                ++g.forced_over_limits;
                accept(p);
            } else {
                at[last] = exits;
            }
        } else if (!at.count(last)) {
            accept(tries.back());
        }
    }

    // 4b. A way into frame 0 (one-shot clips would otherwise lose their opening frames).
    // Leave from a frame playback already reaches, so the new way in joins the playable set.
    std::vector<Transition> so_far;
    bool lands_at_start = false;
    for (auto& [a, choices] : at)
        for (const Transition& t : choices) {
            so_far.push_back(t);
            lands_at_start |= t.landing <= 1;
        }
    std::vector<uint8_t> playable_so_far, reached;   // reached: by a normal step, so it can leave
    restrict_to_strongly_connected(n, so_far, playable_so_far, &reached);
    if (!lands_at_start && n > 3) {
        std::vector<Candidate> froms;
        for (uint32_t a = 1; a < n; ++a)
            if (reached[a] && float(a) >= min_cycle && (!at.count(a) || at[a].size() < max_choices))
                froms.push_back({cost(std::min(a + 1, last), 0), a, 0});
        std::sort(froms.begin(), froms.end(), [](auto& x, auto& y) { return x.cost < y.cost; });
        // The `count` cheapest froms planned into frame 0 within `l`: the best of them.
        auto way_in = [&](const MorphLimits& l, size_t count) {
            std::vector<MorphPlan> tries;
            for (size_t i = 0; i < froms.size() && i < count; ++i) {
                tries.push_back(plan_to(src, froms[i].from, 0, params.mode, l));
                tries.back().transition.cost = froms[i].cost;
            }
            return best_of(tries);
        };
        auto [p, fit] = way_in(limits, 12);
        // A retrace to the start plays the opening at the source's tempo: better than a slow
        // way in.
        const bool retrace_back = back_to_start && back_to_start->kind == TransitionKind::Retrace;
        if (!fit && !retrace_back) {
            // None at the source's tempo (an opening unlike the rest, e.g. a wave still building
            // up): a slower way in beats losing the opening; the walk takes it rarely.
            MorphLimits crawl = limits;
            crawl.slow_band = 3;
            std::tie(p, fit) = way_in(crawl, 4);
        }
        if (fit) {
            accept(p);
        } else if (back_to_start) {
            // No way in from inside the clip: the way back lands on the start instead of the
            // least source-like of the others.
            std::vector<Transition>& exits = at[last];
            if (exits.size() >= max_choices) exits.pop_back();
            exits.push_back(*back_to_start);
        }
    }
    g.candidates_planned = uint32_t(planned);

    for (auto& [a, choices] : at)
        for (const Transition& t : choices) g.transitions.push_back(t);
    std::vector<uint8_t> leavable;   // playable frames reached by a normal step: where to leave from
    restrict_to_strongly_connected(n, g.transitions, g.playable, &leavable);
    detail::tune_walk(src, g, params);
    // Frames the walk rarely reaches (e.g. a one-shot's opening, when no way back lands there)
    // get a transition into them from a frame it does reach, a few rounds.
    for (int round = 0; round < 3 && g.walk.rarest_visits < detail::kMinVisits; ++round) {
        const uint32_t r = g.walk.rarest;
        if (r + 1 >= n) break;
        std::vector<Candidate> froms;
        for (uint32_t a = 1; a < n; ++a) {
            if (!leavable[a] || std::fabs(float(a) - float(r)) < min_jump) continue;
            size_t choices = 0;
            bool distinct = true;   // a second choice to the same landing would only repeat the first
            for (const Transition& t : g.transitions)
                if (t.from == a) ++choices, distinct &= std::fabs(float(t.landing) - float(r)) >= spacing / 2;
            if (choices < max_choices && distinct) froms.push_back({cost(a, r), a, r});
        }
        std::sort(froms.begin(), froms.end(), [](auto& x, auto& y) { return x.cost < y.cost; });
        bool added = false;
        for (size_t i = 0; i < froms.size() && i < 8 && !added; ++i) {
            MorphPlan p = plan_to(src, froms[i].from, r, params.mode, limits);
            ++g.candidates_planned;
            if (!p.within_limits || short_circle(froms[i].from, p.transition.landing)) continue;
            p.transition.cost = froms[i].cost;
            p.transition.weight = 1.0f / ((1.0f + p.transition.cost) * float(p.transition.steps));
            g.transitions.push_back(p.transition);
            added = true;
        }
        if (!added) break;
        restrict_to_strongly_connected(n, g.transitions, g.playable, &leavable);
        detail::tune_walk(src, g, params);
    }
    // Too few locations for a random walk (it settles into a fixed period, or the likeliest
    // continuation is too likely): forward jumps set aside above are admitted at new locations,
    // short and cheap first, one spacing apart, until the walk is random enough.
    std::sort(reserve.begin(), reserve.end(), [](const Transition& x, const Transition& y) {
        return (1 + x.cost) * float(x.steps) < (1 + y.cost) * float(y.steps);   // short and cheap first
    });
    for (size_t i = 0; i < reserve.size() && (g.walk.periodic_runs > 0 || g.walk.surprise < 12);) {
        size_t added = 0;
        for (; i < reserve.size() && added < 2; ++i) {
            const Transition& t = reserve[i];
            if (!leavable[t.from] || !g.playable[t.landing]) continue;
            bool apart = true;
            for (const Transition& o : g.transitions) apart &= std::fabs(float(o.from) - float(t.from)) >= spacing;
            if (!apart) continue;
            g.transitions.push_back(t);
            g.transitions.back().weight = 1.0f / ((1.0f + t.cost) * float(t.steps));
            ++added;
        }
        if (added == 0) break;
        std::sort(g.transitions.begin(), g.transitions.end(), [](const Transition& x, const Transition& y) {
            return x.from != y.from ? x.from < y.from : x.landing < y.landing;
        });
        restrict_to_strongly_connected(n, g.transitions, g.playable, &leavable);
        detail::tune_walk(src, g, params);
    }
    std::vector<uint32_t> locations;
    for (const Transition& t : g.transitions) locations.push_back(t.from);
    locations.erase(std::unique(locations.begin(), locations.end()), locations.end());
    g.locations = uint32_t(locations.size());
    return g;
}

}   // namespace motex
