"""The calibration window of one camera (Tk: every Python has it, and the OpenCV wheel here has no GUI):
the live image scaled by the session's ratio, the polygon drawn as it is clicked, numbered vertices,
and a status line saying what happens next."""
import tkinter

import cv2
import numpy as np

from tycho_cropper.calibration import HELP
from tycho_cropper.calibration import display_from_image

LINE, CLOSING, VERTEX = '#ffd000', '#ff8000', '#ff3030'   # on a grey floor: yellow edges, red vertices


def ppm_of(bgr):
    """A binary PPM of a bgr8 image: the one format Tk's PhotoImage reads without Pillow."""
    rgb = np.ascontiguousarray(bgr[:, :, ::-1])
    return b'P6 %d %d 255 ' % (rgb.shape[1], rgb.shape[0]) + rgb.tobytes()


class CropWindow(object):
    """Tk window for `session` (a CropSession). `on_end(vertices or None)` is called once, with the
    closed polygon's vertices or None when the user cancels (Esc, or the window closed); `say(text)`
    with each new message of the session (for the terminal)."""

    def __init__(self, root, title, session, on_end, say=None):
        self.root, self.session, self.on_end, self.say = root, session, on_end, say
        self.said = None
        self.ended = False
        self.photo = None
        root.title(title)
        self.canvas = tkinter.Canvas(root, width=640, height=480, bg='black', highlightthickness=0,
                                     cursor='crosshair')
        self.canvas.pack(side='top')
        self.image_item = self.canvas.create_image(0, 0, anchor='nw')
        self.status = tkinter.Label(root, anchor='w', justify='left', font=('TkDefaultFont', 10))
        self.status.pack(side='top', fill='x')
        self.canvas.bind('<Button-1>', lambda e: self._then_draw(session.add, e.x, e.y))
        self.canvas.bind('<Button-3>', lambda e: self.close())
        for key in ('<Return>', '<KP_Enter>'):
            root.bind(key, lambda e: self.close())
        for key in ('<BackSpace>', '<Control-z>'):
            root.bind(key, lambda e: self._then_draw(session.undo))
        root.bind('<Escape>', lambda e: self.end(None))
        root.protocol('WM_DELETE_WINDOW', lambda: self.end(None))
        self.draw()

    def _then_draw(self, action, *args):
        action(*args)
        self.draw()

    def show(self, bgr):
        """Displays the full-resolution bgr8 image, scaled by the session's ratio."""
        height, width = bgr.shape[:2]
        self.session.set_image_size(width, height)
        ratio = self.session.ratio
        size = (max(1, int(round(width * ratio))), max(1, int(round(height * ratio))))
        shown = cv2.resize(bgr, size, interpolation=cv2.INTER_AREA) if ratio != 1 else bgr
        self.photo = tkinter.PhotoImage(data=ppm_of(shown), format='PPM')
        self.canvas.itemconfigure(self.image_item, image=self.photo)
        if (int(self.canvas['width']), int(self.canvas['height'])) != size:
            self.canvas.configure(width=size[0], height=size[1])
            self.status.configure(wraplength=size[0])     # the window as wide as the image
        self.draw()

    def draw(self):
        """The polygon so far (numbered vertices, edges, the closing edge dashed) and the status line."""
        self.canvas.delete('polygon')
        points = [display_from_image(x, y, self.session.ratio) for x, y in self.session.vertices]
        for (x0, y0), (x1, y1) in zip(points, points[1:]):
            self.canvas.create_line(x0, y0, x1, y1, fill=LINE, width=2, tags='polygon')
        if len(points) >= 3:
            (x0, y0), (x1, y1) = points[-1], points[0]
            self.canvas.create_line(x0, y0, x1, y1, fill=CLOSING, width=2, dash=(6, 4), tags='polygon')
        for k, (x, y) in enumerate(points):
            self.canvas.create_oval(x - 4, y - 4, x + 4, y + 4, fill=VERTEX, outline='white', tags='polygon')
            self.canvas.create_text(x + 7, y - 7, text=str(k), fill='white', anchor='sw',
                                    font=('TkDefaultFont', 11, 'bold'), tags='polygon')
        self.status.configure(text='%s\n%s' % (self.session.message, HELP))
        if self.say is not None and self.session.message != self.said:
            self.said = self.session.message
            self.say(self.said)

    def close(self):
        vertices = self.session.close()
        self.draw()
        if vertices is not None:
            self.end(vertices)

    def end(self, vertices):
        if not self.ended:
            self.ended = True
            self.on_end(vertices)
