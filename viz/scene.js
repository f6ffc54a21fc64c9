// twolink-pin: the pages' meshcat scene.  TwolinkScene.open(pane, commands) makes the
// viewer (meshcat's script is inlined before this one) in the element ``pane`` and
// replays the scene's commands (base64 msgpack, as viz/scene.py lowers them).
(function (root) {
  "use strict";
  function bytes(b64) {
    var s = atob(b64), out = new Uint8Array(s.length);
    for (var i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out;
  }
  function open(pane, commands) {
    var viewer = new MeshCat.Viewer(pane);
    commands.forEach(function (c) { viewer.handle_command_bytearray(bytes(c)); });
    return viewer;
  }
  root.TwolinkScene = {open: open};
})(window);
