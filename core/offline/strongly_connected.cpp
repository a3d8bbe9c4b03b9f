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

void restrict_to_strongly_connected(uint32_t n, std::vector<Transition>& transitions, std::vector<uint8_t>& playable) {
    std::vector<std::vector<uint32_t>> out(n);
    for (uint32_t f = 0; f + 1 < n; ++f) out[f].push_back(f + 1);
    for (const Transition& t : transitions) out[t.from].push_back(t.landing);
    std::vector<int> comp = strongly_connected_components(n, out);
    std::map<int, uint32_t> sizes;
    for (int c : comp) ++sizes[c];
    int best = comp.empty() ? 0 : comp[0];
    for (auto [c, size] : sizes)
        if (size > sizes[best]) best = c;
    playable.assign(n, 0);
    for (uint32_t f = 0; f < n; ++f) playable[f] = comp[f] == best && sizes[best] > 1;
    std::erase_if(transitions, [&](const Transition& t) { return !playable[t.from] || !playable[t.landing]; });
}

}   // namespace motex
