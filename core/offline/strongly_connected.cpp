// The playable set: the largest strongly connected set of frames of a transition graph
// (edges frame -> frame + 1 and frame -> landing), so playback never reaches a dead end.
#include <algorithm>
#include <map>

#include "core/offline/transition_graph.h"

namespace motex {

namespace {

// Iterative Tarjan over frames with edges f -> f + 1 and the transitions.
std::vector<int> strongly_connected_components(uint32_t n, const std::vector<std::vector<uint32_t>>& out) {
    std::vector<int> index(n, -1), low(n, 0), comp(n, -1);
    std::vector<uint8_t> on_stack(n, 0);
    std::vector<uint32_t> stack;
    int next_index = 0, next_comp = 0;
    struct Frame {
        uint32_t v;
        size_t edge;
    };
    std::vector<Frame> call;
    for (uint32_t root = 0; root < n; ++root) {
        if (index[root] >= 0) continue;
        call.push_back({root, 0});
        index[root] = low[root] = next_index++;
        stack.push_back(root);
        on_stack[root] = 1;
        while (!call.empty()) {
            Frame& fr = call.back();
            if (fr.edge < out[fr.v].size()) {
                uint32_t w = out[fr.v][fr.edge++];
                if (index[w] < 0) {
                    index[w] = low[w] = next_index++;
                    stack.push_back(w);
                    on_stack[w] = 1;
                    call.push_back({w, 0});
                } else if (on_stack[w]) {
                    low[fr.v] = std::min(low[fr.v], index[w]);
                }
                continue;
            }
            uint32_t v = fr.v;
            call.pop_back();
            if (!call.empty()) low[call.back().v] = std::min(low[call.back().v], low[v]);
            if (low[v] == index[v]) {
                uint32_t w;
                do {
                    w = stack.back();
                    stack.pop_back();
                    on_stack[w] = 0;
                    comp[w] = next_comp;
                } while (w != v);
                ++next_comp;
            }
        }
    }
    return comp;
}

}   // namespace

void restrict_to_strongly_connected(uint32_t n, std::vector<Transition>& transitions, std::vector<uint8_t>& playable,
                                    std::vector<uint8_t>* leavable) {
    // Playback's state is a frame and how it got there: node 2f is f reached by a normal step
    // (its transitions may be taken), node 2f + 1 is f reached by a transition's landing (only
    // the normal step on; core/runtime/player.cpp). The last frame is a dead end, left however
    // it was reached. A landing on a location does not reach that location's transitions.
    std::vector<std::vector<uint32_t>> out(2 * size_t(n));
    for (uint32_t f = 0; f + 1 < n; ++f) {
        out[2 * f].push_back(2 * (f + 1));
        out[2 * f + 1].push_back(2 * (f + 1));
    }
    for (const Transition& t : transitions) {
        if (t.from >= n || t.landing >= n) continue;
        out[2 * t.from].push_back(2 * t.landing + 1);
        if (t.from + 1 == n) out[2 * t.from + 1].push_back(2 * t.landing + 1);
    }
    std::vector<int> comp = strongly_connected_components(2 * n, out);
    // The component with the most distinct frames.
    std::map<int, uint32_t> frames;
    for (uint32_t f = 0; f < n; ++f) {
        ++frames[comp[2 * f]];
        if (comp[2 * f + 1] != comp[2 * f]) ++frames[comp[2 * f + 1]];
    }
    int best = comp.empty() ? 0 : comp[0];
    for (auto [c, count] : frames)
        if (count > frames[best]) best = c;
    const bool cycle = frames[best] > 1;
    playable.assign(n, 0);
    std::vector<uint8_t> normal(n, 0);
    for (uint32_t f = 0; f < n; ++f) {
        normal[f] = cycle && comp[2 * f] == best;
        playable[f] = cycle && (normal[f] || comp[2 * f + 1] == best);
    }
    std::erase_if(transitions, [&](const Transition& t) {
        if (t.from >= n || t.landing >= n) return true;
        const bool leaves = normal[t.from] || (t.from + 1 == n && playable[t.from]);
        return !leaves || comp[2 * t.landing + 1] != best;
    });
    if (leavable) *leavable = std::move(normal);
}

}   // namespace motex
