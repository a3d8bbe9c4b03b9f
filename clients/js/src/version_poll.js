// A texture's version, polled while a stream plays (MotexStream, MotexMuxStream): a live stream
// keeps playing the version it started on, so a replaced texture is found by asking.

/**
 * Every `ms` (0: never), GET the texture; calls onNew(version) when its version is neither the
 * stream's nor one already announced. `state()` gives {textureId, version, running, announced}.
 * Returns the timer, or null.
 */
export function pollTextureVersion(client, ms, state, onNew) {
  if (!ms) return null;
  let polling = false;
  const timer = setInterval(async () => {
    const s = state();
    if (!s.version || !s.textureId || polling) return;
    polling = true;
    try {
      const t = await client.texture(s.textureId);
      const now = state();
      if (now.running && now.version && t.version !== now.version && t.version !== now.announced) onNew(t.version);
    } catch {
      // gone or unreachable: the stream itself will say so
    } finally {
      polling = false;
    }
  }, ms);
  timer.unref?.();
  return timer;
}
