// Test DICOM files through GDCM's writers; see dicom_writer.hpp.
#include "dicom_writer.hpp"

#include <gdcmAttribute.h>
#include <gdcmImage.h>
#include <gdcmImageChangeTransferSyntax.h>
#include <gdcmImageWriter.h>
#include <gdcmMediaStorage.h>
#include <gdcmReader.h>
#include <gdcmSequenceOfItems.h>
#include <gdcmTrace.h>
#include <gdcmWriter.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace clrender::test {
namespace {

const char* const kStudyUid = "1.2.826.0.1.3680043.2.1143.7.100";

// GDCM's warnings go to std::cerr; the tests check that nothing does.
void quiet() {
  gdcm::Trace::WarningOff();
  gdcm::Trace::DebugOff();
}

std::string ds_text(const std::array<double, 3>& v) {
  std::ostringstream s;
  s.precision(10);
  s << v[0] << "\\" << v[1] << "\\" << v[2];
  return s.str();
}

void put(gdcm::DataSet& ds, std::uint16_t group, std::uint16_t element, const std::string& text,
         gdcm::VR vr) {
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(vr);
  std::string value = text;
  if (value.size() % 2) value += vr == gdcm::VR::UI ? '\0' : ' ';
  de.SetByteValue(value.data(), gdcm::VL(std::uint32_t(value.size())));
  ds.Replace(de);
}

std::array<double, 3> normal_of(const DicomSeries& s) {
  const auto& r = s.row;
  const auto& c = s.column;
  return {r[1] * c[2] - r[2] * c[1], r[2] * c[0] - r[0] * c[2], r[0] * c[1] - r[1] * c[0]};
}

std::array<double, 3> position_of(const DicomSeries& s, int k) {
  const std::array<double, 3> n = normal_of(s);
  const double d = s.offsets.empty() ? k * s.slice_spacing : s.offsets.at(std::size_t(k));
  return {s.origin[0] + d * n[0] + k * s.shear[0], s.origin[1] + d * n[1] + k * s.shear[1],
          s.origin[2] + d * n[2] + k * s.shear[2]};
}

// Stored samples of slices `slices` (in that order), little-endian.
std::vector<char> pixels(const DicomSeries& s, const std::vector<int>& slices) {
  const std::size_t es = std::size_t(s.bits / 8);
  std::vector<char> out;
  for (int k : slices) {
    for (int j = 0; j < s.dims.y; ++j) {
      for (int i = 0; i < s.dims.x; ++i) {
        const double v = s.value(i, j, k);
        // Only the cast of the stored type: the other may not hold v.
        char bytes[2];
        if (s.bits == 8 && s.is_signed) {
          const std::int8_t t = std::int8_t(v);
          std::memcpy(bytes, &t, 1);
        } else if (s.bits == 8) {
          const std::uint8_t t = std::uint8_t(v);
          std::memcpy(bytes, &t, 1);
        } else if (s.is_signed) {
          const std::int16_t t = std::int16_t(v);
          std::memcpy(bytes, &t, 2);
        } else {
          const std::uint16_t t = std::uint16_t(v);
          std::memcpy(bytes, &t, 2);
        }
        out.insert(out.end(), bytes, bytes + es);
      }
    }
  }
  return out;
}

gdcm::TransferSyntax syntax_of(const std::string& name) {
  if (name.empty()) return gdcm::TransferSyntax::ExplicitVRLittleEndian;
  if (name == "implicit") return gdcm::TransferSyntax::ImplicitVRLittleEndian;
  if (name == "big-endian") return gdcm::TransferSyntax::ExplicitVRBigEndian;
  if (name == "rle") return gdcm::TransferSyntax::RLELossless;
  if (name == "jpeg-lossless") return gdcm::TransferSyntax::JPEGLosslessProcess14_1;
  if (name == "jpeg-ls") return gdcm::TransferSyntax::JPEGLSLossless;
  if (name == "jpeg2000") return gdcm::TransferSyntax::JPEG2000Lossless;
  throw std::runtime_error("dicom_writer: unknown transfer syntax " + name);
}

// The image of `frames` slices (their samples in `data`), in `syntax`.
gdcm::Image make_image(const DicomSeries& s, int frames, const std::vector<char>& data,
                       const std::array<double, 3>& origin) {
  gdcm::Image image;
  image.SetNumberOfDimensions(frames > 1 ? 3 : 2);
  image.SetDimension(0, unsigned(s.dims.x));
  image.SetDimension(1, unsigned(s.dims.y));
  if (frames > 1) image.SetDimension(2, unsigned(frames));
  gdcm::PixelFormat pf(s.bits == 8
                           ? (s.is_signed ? gdcm::PixelFormat::INT8 : gdcm::PixelFormat::UINT8)
                           : (s.is_signed ? gdcm::PixelFormat::INT16 : gdcm::PixelFormat::UINT16));
  image.SetPixelFormat(pf);
  image.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
  image.SetOrigin(origin.data());
  image.SetOrigin(2, origin[2]);  // a 2-D image keeps only x and y otherwise
  const double dircos[6] = {s.row[0], s.row[1], s.row[2], s.column[0], s.column[1], s.column[2]};
  image.SetDirectionCosines(dircos);
  // GDCM's spacing: x between columns, y between rows.
  image.SetSpacing(0, s.column_spacing);
  image.SetSpacing(1, s.row_spacing);
  image.SetSpacing(2, s.slice_spacing);
  image.SetSlope(s.slope);
  image.SetIntercept(s.intercept);
  gdcm::DataElement pixel(gdcm::Tag(0x7fe0, 0x0010));
  pixel.SetByteValue(data.data(), gdcm::VL(std::uint32_t(data.size())));
  image.SetDataElement(pixel);
  image.SetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
  return image;
}

void write_image(const std::string& path, const gdcm::Image& raw, const DicomSeries& s,
                 const std::string& sop_class, const std::string& sop_uid, int instance,
                 const std::function<void(gdcm::DataSet&)>& edit = {}) {
  quiet();
  // GDCM's filters keep what they are given in reference-counted pointers,
  // so it must live on the heap; declared first, it outlives them.
  const gdcm::SmartPointer<gdcm::Image> owned = new gdcm::Image(raw);
  const gdcm::TransferSyntax ts = syntax_of(s.transfer_syntax);
  gdcm::ImageChangeTransferSyntax change;
  gdcm::ImageWriter writer;
  if (ts != gdcm::TransferSyntax::ExplicitVRLittleEndian) {
    change.SetTransferSyntax(ts);
    change.SetInput(*owned);
    if (!change.Change())
      throw std::runtime_error("dicom_writer: GDCM cannot encode " + s.transfer_syntax);
    writer.SetImage(change.GetOutput());
  } else {
    writer.SetImage(*owned);
  }
  gdcm::DataSet& ds = writer.GetFile().GetDataSet();
  put(ds, 0x0008, 0x0016, sop_class, gdcm::VR::UI);
  put(ds, 0x0008, 0x0018, sop_uid, gdcm::VR::UI);
  put(ds, 0x0008, 0x0060, s.modality, gdcm::VR::CS);
  put(ds, 0x0008, 0x103e, s.description, gdcm::VR::LO);
  put(ds, 0x0020, 0x000d, kStudyUid, gdcm::VR::UI);
  put(ds, 0x0020, 0x000e, s.series_uid, gdcm::VR::UI);
  put(ds, 0x0020, 0x0013, std::to_string(instance), gdcm::VR::IS);
  if (edit) edit(ds);
  writer.SetFileName(path.c_str());
  if (!writer.Write()) throw std::runtime_error("dicom_writer: cannot write " + path);
}

// A nested item holding one element.
gdcm::Item item_with(const gdcm::DataElement& de) {
  gdcm::Item item;
  item.SetVLToUndefined();
  item.GetNestedDataSet().Insert(de);
  return item;
}

gdcm::DataElement sequence(std::uint16_t group, std::uint16_t element,
                           const std::vector<gdcm::Item>& items) {
  gdcm::SmartPointer<gdcm::SequenceOfItems> sq = new gdcm::SequenceOfItems;
  sq->SetLengthToUndefined();
  for (const gdcm::Item& item : items) sq->AddItem(item);
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(gdcm::VR::SQ);
  de.SetValue(*sq);
  de.SetVLToUndefined();
  return de;
}

gdcm::DataElement text_element(std::uint16_t group, std::uint16_t element, const std::string& text,
                               gdcm::VR vr) {
  gdcm::DataSet ds;
  put(ds, group, element, text, vr);
  return ds.GetDataElement(gdcm::Tag(group, element));
}

}  // namespace

std::vector<std::string> write_dicom_series(const std::string& dir, const DicomSeries& s,
                                            const std::vector<int>& skip) {
  std::vector<std::string> names;
  const int n = s.dims.z;
  for (int k = 0; k < n; ++k) {
    // A fixed shuffle: name order is neither position nor instance order.
    const std::string name = s.name_prefix + std::to_string(1000 + (k * 7919 + 13) % 9000);
    names.push_back(name);
    if (std::find(skip.begin(), skip.end(), k) != skip.end()) continue;
    const gdcm::Image image = make_image(s, 1, pixels(s, {k}), position_of(s, k));
    // Instance numbers run against position, as they may.
    write_image(dir + "/" + name, image, s,
                s.modality == "MR" ? "1.2.840.10008.5.1.4.1.1.4" : "1.2.840.10008.5.1.4.1.1.2",
                s.series_uid + "." + std::to_string(k + 1), n - k);
  }
  return names;
}

void write_dicom_multiframe(const std::string& path, const DicomSeries& s) {
  const int n = s.dims.z;
  std::vector<int> order;
  for (int k = n - 1; k >= 0; --k) order.push_back(k);
  const gdcm::Image image = make_image(s, n, pixels(s, order), position_of(s, n - 1));
  const bool mr = s.modality == "MR";
  const std::string sop_class = mr ? "1.2.840.10008.5.1.4.1.1.4.1" : "1.2.840.10008.5.1.4.1.1.2.1";
  write_image(path, image, s, sop_class, s.series_uid + ".1", 1);
  // Replace whatever GDCM wrote for the functional groups with frames in
  // reverse position order, each with its own position.
  gdcm::Reader reader;
  reader.SetFileName(path.c_str());
  if (!reader.Read()) throw std::runtime_error("dicom_writer: cannot read back " + path);
  gdcm::DataSet& ds = reader.GetFile().GetDataSet();
  std::ostringstream spacing;
  spacing.precision(10);
  spacing << s.row_spacing << "\\" << s.column_spacing;
  std::ostringstream thickness;
  thickness << s.slice_spacing;
  gdcm::Item shared;
  shared.SetVLToUndefined();
  {
    gdcm::Item measures;
    measures.SetVLToUndefined();
    measures.GetNestedDataSet().Insert(text_element(0x0028, 0x0030, spacing.str(), gdcm::VR::DS));
    measures.GetNestedDataSet().Insert(text_element(0x0018, 0x0050, thickness.str(), gdcm::VR::DS));
    shared.GetNestedDataSet().Insert(sequence(0x0028, 0x9110, {measures}));
    const std::array<double, 6> iop{s.row[0],    s.row[1],    s.row[2],
                                    s.column[0], s.column[1], s.column[2]};
    std::ostringstream o;
    o.precision(10);
    for (int c = 0; c < 6; ++c) o << (c ? "\\" : "") << iop[std::size_t(c)];
    shared.GetNestedDataSet().Insert(
        sequence(0x0020, 0x9116, {item_with(text_element(0x0020, 0x0037, o.str(), gdcm::VR::DS))}));
    if (s.slope != 1.0 || s.intercept != 0.0 || !mr) {
      gdcm::Item transform;
      transform.SetVLToUndefined();
      std::ostringstream a, b;
      a << s.intercept;
      b << s.slope;
      transform.GetNestedDataSet().Insert(text_element(0x0028, 0x1052, a.str(), gdcm::VR::DS));
      transform.GetNestedDataSet().Insert(text_element(0x0028, 0x1053, b.str(), gdcm::VR::DS));
      transform.GetNestedDataSet().Insert(text_element(0x0028, 0x1054, "HU", gdcm::VR::LO));
      shared.GetNestedDataSet().Insert(sequence(0x0028, 0x9145, {transform}));
    }
  }
  std::vector<gdcm::Item> frames;
  for (int f = 0; f < n; ++f) {
    gdcm::Item frame;
    frame.SetVLToUndefined();
    frame.GetNestedDataSet().Insert(sequence(
        0x0020, 0x9113,
        {item_with(text_element(0x0020, 0x0032, ds_text(position_of(s, order[std::size_t(f)])),
                                gdcm::VR::DS))}));
    frames.push_back(frame);
  }
  ds.Replace(sequence(0x5200, 0x9229, {shared}));
  ds.Replace(sequence(0x5200, 0x9230, frames));
  // The top-level plane attributes belong in the functional groups alone.
  for (const gdcm::Tag& t :
       {gdcm::Tag(0x0020, 0x0032), gdcm::Tag(0x0020, 0x0037), gdcm::Tag(0x0028, 0x0030),
        gdcm::Tag(0x0028, 0x1052), gdcm::Tag(0x0028, 0x1053)}) {
    ds.Remove(t);
  }
  put(ds, 0x0028, 0x0008, std::to_string(n), gdcm::VR::IS);
  gdcm::Writer writer;
  writer.SetFile(reader.GetFile());
  writer.SetFileName(path.c_str());
  if (!writer.Write()) throw std::runtime_error("dicom_writer: cannot rewrite " + path);
}

void write_dicom_report(const std::string& path, const std::string& series_uid) {
  quiet();
  gdcm::Writer writer;
  gdcm::File& file = writer.GetFile();
  gdcm::DataSet& ds = file.GetDataSet();
  put(ds, 0x0008, 0x0016, "1.2.840.10008.5.1.4.1.1.88.11", gdcm::VR::UI);
  put(ds, 0x0008, 0x0018, series_uid + ".999", gdcm::VR::UI);
  put(ds, 0x0008, 0x0060, "SR", gdcm::VR::CS);
  put(ds, 0x0020, 0x000d, kStudyUid, gdcm::VR::UI);
  put(ds, 0x0020, 0x000e, series_uid, gdcm::VR::UI);
  file.GetHeader().SetDataSetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
  writer.SetFileName(path.c_str());
  writer.SetCheckFileMetaInformation(true);
  if (!writer.Write()) throw std::runtime_error("dicom_writer: cannot write " + path);
}

void rewrite_dicom_position(const std::string& in, const std::string& out,
                            const std::array<double, 3>& position, const std::string& sop_uid) {
  quiet();
  gdcm::Reader reader;
  reader.SetFileName(in.c_str());
  if (!reader.Read()) throw std::runtime_error("dicom_writer: cannot read " + in);
  gdcm::DataSet& ds = reader.GetFile().GetDataSet();
  put(ds, 0x0020, 0x0032, ds_text(position), gdcm::VR::DS);
  put(ds, 0x0008, 0x0018, sop_uid, gdcm::VR::UI);
  gdcm::FileMetaInformation& meta = reader.GetFile().GetHeader();
  put(meta, 0x0002, 0x0003, sop_uid, gdcm::VR::UI);
  gdcm::Writer writer;
  writer.SetFile(reader.GetFile());
  writer.SetFileName(out.c_str());
  if (!writer.Write()) throw std::runtime_error("dicom_writer: cannot write " + out);
}

}  // namespace clrender::test
