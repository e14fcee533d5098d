#include "densik/viz/svg_document.h"

#include <array>
#include <cstdio>

namespace densik::viz {

std::string Number(double value, int decimals) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", decimals, value);
  std::string out = text;
  if (out.find('.') != std::string::npos) {
    while (out.back() == '0') out.pop_back();
    if (out.back() == '.') out.pop_back();
  }
  return out == "-0" ? "0" : out;
}

const std::string& SeriesColour(size_t index) {
  static const std::array<std::string, 8> kColours = {"#d62728", "#1f77b4", "#2ca02c", "#ff7f0e",
                                                      "#9467bd", "#8c564b", "#e377c2", "#17becf"};
  return kColours[index % kColours.size()];
}

std::string Escape(std::string_view text) {
  std::string out;
  for (const char c : text) {
    if (c == '<') {
      out += "&lt;";
    } else if (c == '>') {
      out += "&gt;";
    } else if (c == '&') {
      out += "&amp;";
    } else {
      out += c;
    }
  }
  return out;
}

namespace {

std::string WithAttributes(std::string element, std::string_view attributes) {
  if (!attributes.empty()) {
    element += ' ';
    element += attributes;
  }
  return element;
}

}  // namespace

SvgDocument::SvgDocument(double width, double height, std::string_view view_box,
                         std::string_view attributes) {
  std::string open = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + Number(width, 0) +
                     "\" height=\"" + Number(height, 0) + "\"";
  if (!view_box.empty()) open += " viewBox=\"" + std::string(view_box) + "\"";
  body_ = WithAttributes(open, attributes) + ">\n";
}

void SvgDocument::Rect(double x, double y, double width, double height,
                       std::string_view attributes) {
  body_ += WithAttributes("<rect x=\"" + Number(x) + "\" y=\"" + Number(y) + "\" width=\"" +
                              Number(width) + "\" height=\"" + Number(height) + "\"",
                          attributes) +
           "/>\n";
}

void SvgDocument::Line(Point from, Point to, std::string_view attributes) {
  body_ += WithAttributes("<line x1=\"" + Number(from.x) + "\" y1=\"" + Number(from.y) +
                              "\" x2=\"" + Number(to.x) + "\" y2=\"" + Number(to.y) + "\"",
                          attributes) +
           "/>\n";
}

void SvgDocument::Circle(Point centre, double radius, std::string_view attributes,
                         std::string_view tooltip) {
  const std::string open = WithAttributes("<circle cx=\"" + Number(centre.x) + "\" cy=\"" +
                                              Number(centre.y) + "\" r=\"" + Number(radius) + "\"",
                                          attributes);
  body_ +=
      tooltip.empty() ? open + "/>\n" : open + "><title>" + Escape(tooltip) + "</title></circle>\n";
}

void SvgDocument::Polyline(std::span<const Point> points, std::string_view attributes) {
  std::string list;
  for (const Point& p : points) {
    if (!list.empty()) list += " ";
    list += Number(p.x) + "," + Number(p.y);
  }
  body_ += WithAttributes("<polyline fill=\"none\" points=\"" + list + "\"", attributes) + "/>\n";
}

void SvgDocument::Text(Point at, std::string_view text, std::string_view attributes) {
  body_ +=
      WithAttributes("<text x=\"" + Number(at.x) + "\" y=\"" + Number(at.y) + "\"", attributes) +
      ">" + Escape(text) + "</text>\n";
}

void SvgDocument::BeginGroup(std::string_view attributes) {
  body_ += WithAttributes("<g", attributes) + ">\n";
}

void SvgDocument::EndGroup() { body_ += "</g>\n"; }

std::string SvgDocument::Finish() const { return body_ + "</svg>\n"; }

}  // namespace densik::viz
