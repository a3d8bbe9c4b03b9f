// Draco decoding over an emscripten Draco decoder module: npm `draco3d`'s
// createDecoderModule(), or the `DracoDecoderModule` of a draco_decoder.js a page loads (three.js
// ships one). Synchronous once the module is ready, so frames decode in stream order.

/** Wraps a ready decoder module: {decodePositions(bytes, int32?), decodeMesh(bytes)}. */
export function createDracoDecoder(module) {
  const M = module;
  if (!M || typeof M.Decoder !== 'function') throw new TypeError('createDracoDecoder: not a Draco decoder module');
  const decoder = new M.Decoder();

  function decodeGeometry(bytes, wantMesh) {
    const buffer = new M.DecoderBuffer();
    buffer.Init(new Int8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength), bytes.byteLength);
    const type = decoder.GetEncodedGeometryType(buffer);
    const isMesh = type === M.TRIANGULAR_MESH;
    if (wantMesh && !isMesh) {
      M.destroy(buffer);
      throw new Error('Draco buffer is not a mesh');
    }
    const geometry = isMesh ? new M.Mesh() : new M.PointCloud();
    const status = isMesh ? decoder.DecodeBufferToMesh(buffer, geometry)
                          : decoder.DecodeBufferToPointCloud(buffer, geometry);
    M.destroy(buffer);
    if (!status.ok() || geometry.ptr === 0) {
      M.destroy(geometry);
      throw new Error(`Draco decode failed: ${status.error_msg()}`);
    }
    return geometry;
  }

  // POSITION of every point as float32 (int32 attributes of encoding=delta: exact integers).
  function readPositions(geometry, int32) {
    const id = decoder.GetAttributeId(geometry, M.POSITION);
    if (id < 0) throw new Error('Draco buffer has no POSITION attribute');
    const attribute = decoder.GetAttribute(geometry, id);
    const length = geometry.num_points() * attribute.num_components();
    const bytes = length * 4;
    const ptr = M._malloc(bytes);
    try {
      decoder.GetAttributeDataArrayForAllPoints(geometry, attribute, int32 ? M.DT_INT32 : M.DT_FLOAT32, bytes, ptr);
      return int32 ? new Int32Array(M.HEAP32.buffer, ptr, length).slice()
                   : new Float32Array(M.HEAPF32.buffer, ptr, length).slice();
    } finally {
      M._free(ptr);
    }
  }

  return {
    /** A FRAME's point cloud: Float32Array xyz (int32: Int32Array, for encoding=delta). */
    decodePositions(bytes, int32 = false) {
      const geometry = decodeGeometry(bytes, false);
      try {
        return readPositions(geometry, int32);
      } finally {
        M.destroy(geometry);
      }
    },
    /** The topology mesh: {positions, index (Uint32Array), vertexCount, faceCount}. */
    decodeMesh(bytes) {
      const mesh = decodeGeometry(bytes, true);
      try {
        const positions = readPositions(mesh, false);
        const faces = mesh.num_faces();
        const length = faces * 3;
        const ptr = M._malloc(length * 4);
        let index;
        try {
          decoder.GetTrianglesUInt32Array(mesh, length * 4, ptr);
          index = new Uint32Array(M.HEAPU32.buffer, ptr, length).slice();
        } finally {
          M._free(ptr);
        }
        return { positions, index, vertexCount: positions.length / 3, faceCount: faces };
      } finally {
        M.destroy(mesh);
      }
    },
  };
}

let defaultDecoder = null;

/**
 * The Draco decoder to use: `given` as is when it has decodePositions (already wrapped), wrapped
 * when it is a module (or a Promise of one); else npm `draco3d`, loaded once.
 */
export async function resolveDracoDecoder(given) {
  if (given) {
    const value = await given;
    return typeof value.decodePositions === 'function' ? value : createDracoDecoder(value);
  }
  if (!defaultDecoder) {
    defaultDecoder = (async () => {
      let draco3d;
      try {
        draco3d = (await import('draco3d')).default;
      } catch (e) {
        throw new Error(`no Draco decoder: pass {draco} to MotexClient or install draco3d (${e.message})`);
      }
      return createDracoDecoder(await draco3d.createDecoderModule({}));
    })();
    defaultDecoder.catch(() => { defaultDecoder = null; });
  }
  return defaultDecoder;
}
