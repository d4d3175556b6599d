dynamics: {plugin: d, params: {b: true, i: 3, big: -0x7f, w: 2.5, s: y, a: [1, 2.5], il: [1, 2], sl: [p, q], Q: [[1, 0], [0, 1]]}}
costs: [{plugin: c, params: {w: 0, a: [1, 2, 3, 4, 5], Q: [[1], [1, 2]]}}]
world: {plugin: f, params: {i: 2.5, s: z, sl: [1, [2]]}}
