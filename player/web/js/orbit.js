// Mouse, touch and wheel orbit + zoom over one element, through Pointer Events (one code path for
// mouse, pen and touch). Dragging changes azimuth / elevation; a pinch or the wheel zooms.
export class OrbitControls {
  constructor(element, { azimuth = 0, elevation = 0, zoom = 1, onChange = () => {} } = {}) {
    this.azimuth = azimuth;
    this.elevation = elevation;
    this.zoom = zoom;
    this.onChange = onChange;
    this.pointers = new Map();
    this.pinchDistance = 0;
    element.style.touchAction = 'none'; // the page must not scroll or zoom under the gestures
    element.addEventListener('pointerdown', (e) => {
      element.setPointerCapture(e.pointerId);
      this.pointers.set(e.pointerId, { x: e.clientX, y: e.clientY });
      this.pinchDistance = this.currentPinch();
    });
    element.addEventListener('pointermove', (e) => this.move(e));
    const up = (e) => {
      this.pointers.delete(e.pointerId);
      this.pinchDistance = this.currentPinch();
    };
    element.addEventListener('pointerup', up);
    element.addEventListener('pointercancel', up);
    element.addEventListener('wheel', (e) => {
      e.preventDefault();
      this.setZoom(this.zoom * Math.exp(-e.deltaY * 0.001));
    }, { passive: false });
  }

  currentPinch() {
    if (this.pointers.size !== 2) return 0;
    const [a, b] = [...this.pointers.values()];
    return Math.hypot(a.x - b.x, a.y - b.y);
  }

  move(e) {
    const p = this.pointers.get(e.pointerId);
    if (!p) return;
    const dx = e.clientX - p.x, dy = e.clientY - p.y;
    p.x = e.clientX;
    p.y = e.clientY;
    if (this.pointers.size === 1) {
      // Dragging right turns the object right: the camera moves the other way round.
      this.set(this.azimuth - dx * 0.4, this.elevation + dy * 0.4);
    } else if (this.pointers.size === 2) {
      const d = this.currentPinch();
      if (this.pinchDistance > 0) this.setZoom(this.zoom * d / this.pinchDistance);
      this.pinchDistance = d;
    }
  }

  set(azimuth, elevation) {
    this.azimuth = ((azimuth % 360) + 360) % 360;
    this.elevation = Math.max(-90, Math.min(90, elevation));
    this.onChange();
  }

  setZoom(zoom) {
    this.zoom = Math.max(0.2, Math.min(8, zoom));
    this.onChange();
  }
}
